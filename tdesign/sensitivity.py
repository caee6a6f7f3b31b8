"""Global sensitivity of a figure of merit to the toleranced parameters, from one sample (pure).

Which measure, and why
----------------------
The samples of a tolerance study are a few hundred scrambled Sobol points, each one
model run (a workspace scan and a modulation analysis, about a second). Two measures
are computed from those same runs, without extra ones:

First-order index ``S_i`` (the ranking)
    ``S_i = Var(E[Y | X_i]) / Var(Y)``, the share of the output's variance that
    ``X_i`` alone explains, estimated from the given data by the correlation ratio:
    sort the samples by ``X_i``, cut them into ``B = round(sqrt(N))`` equal-count bins,
    ``eta^2 = sum_b n_b (mean_b - mean)^2 / sum (y - mean)^2``. With ``N`` samples and
    ``B`` bins ``eta^2`` is biased upwards by about ``(B - 1) / (N - 1)`` for an
    input that does not matter, so the index is the adjusted value
    ``1 - (1 - eta^2) (N - 1) / (N - B)``, clipped to ``[0, 1]`` (the same correction
    as adjusted R^2). Unlike a correlation it sees effects that are not monotone: a
    deviation from congruence (``b1 != b0``) may shrink the narrow region for either
    sign, which a rank correlation reports as about zero. The Saltelli / Jansen
    estimators of the same index need ``N (d + 2)`` runs on a dedicated design
    (4096 runs for 6 parameters and 512 base points); the binned estimator needs
    only the ``N`` runs already made, and Sobol points fill each bin evenly.
Spearman rank correlation ``rho_i`` (the sign)
    The Pearson correlation of the ranks of ``X_i`` and ``Y``: the direction of a
    monotone effect, insensitive to the scale and outliers of ``Y`` (``M`` drops to
    ``0`` when the modulation fails). With nearly independent Sobol inputs it equals
    the standardised rank regression coefficient.

A parameter that does not vary, or an output that does not vary, gets ``0.0`` for both
(nothing to explain); :func:`most_influential` then returns ``None``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["first_order_index", "most_influential", "sensitivities", "spearman"]

FloatArray = npt.NDArray[np.float64]


def _varies(v: FloatArray) -> bool:
    return bool(v.size > 1 and np.ptp(v) > 0.0)


def first_order_index(x: npt.ArrayLike, y: npt.ArrayLike, bins: int | None = None) -> float:
    """Bias-adjusted correlation-ratio estimate of the first-order index of ``x`` on ``y`` [-].

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Input and output samples.
    bins : int, optional
        Equal-count bins of ``x`` (default ``round(sqrt(n))``, at least 2).
    """
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = ys.size
    if not (_varies(xs) and _varies(ys)) or n < 4:
        return 0.0
    b = max(2, round(np.sqrt(n))) if bins is None else int(bins)
    b = min(b, n - 1)
    order = np.argsort(xs, kind="stable")
    labels = np.empty(n, dtype=np.intp)
    labels[order] = (np.arange(n) * b) // n
    counts = np.bincount(labels, minlength=b).astype(float)
    means = np.bincount(labels, weights=ys, minlength=b) / counts
    mean = ys.mean()
    eta2 = float((counts * (means - mean) ** 2).sum() / ((ys - mean) ** 2).sum())
    adjusted = 1.0 - (1.0 - eta2) * (n - 1) / (n - b)
    return float(min(1.0, max(0.0, adjusted)))


def spearman(x: npt.ArrayLike, y: npt.ArrayLike) -> float:
    """Spearman rank correlation of ``x`` and ``y`` (average ranks for ties) [-]."""
    from scipy.stats import rankdata

    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not (_varies(xs) and _varies(ys)):
        return 0.0
    rx, ry = rankdata(xs) - (xs.size + 1) / 2.0, rankdata(ys) - (ys.size + 1) / 2.0
    return float(np.clip((rx * ry).sum() / np.sqrt((rx * rx).sum() * (ry * ry).sum()), -1.0, 1.0))


def sensitivities(
    inputs: Mapping[str, npt.ArrayLike], y: npt.ArrayLike
) -> dict[str, dict[str, float]]:
    """``{"first_order": {name: S_i}, "spearman": {name: rho_i}}`` of ``y`` on every input."""
    return {
        "first_order": {k: first_order_index(v, y) for k, v in inputs.items()},
        "spearman": {k: spearman(v, y) for k, v in inputs.items()},
    }


def most_influential(indices: Mapping[str, float], names: Sequence[str] | None = None) -> str | None:
    """The name with the largest index (first in order on a tie); ``None`` when all are zero."""
    keys = list(names if names is not None else indices)
    if not keys:
        return None
    best = max(keys, key=lambda k: indices[k])
    return best if indices[best] > 0.0 else None
