"""``python -m tdesign``: the command line."""

from tdesign.cli import main

if __name__ == "__main__":
    main()
