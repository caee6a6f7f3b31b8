"""Figures, one module per topic; the outer ring (imports matplotlib, never the CLI)."""
