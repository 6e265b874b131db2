"""The statistics of the comparison: confidence intervals, paired tests, and the verdict.

Every cell of ``qmpc compare`` is a set of seeded runs, and the same seed means the same
perturbation (noise, push, friction, payload) for every variant, so the variants are
compared *paired*: per seed, the difference of a metric. The verdict of a comparison is a
tie unless the paired difference is significant after the Holm-Bonferroni correction over
the whole report's family of comparisons (so that a report of many cells does not find
differences by chance).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

#: The level of every interval and test.
ALPHA = 0.05


def mean_ci(values, alpha: float = ALPHA) -> dict:
    """Mean and the ``1 - alpha`` confidence interval of the mean (Student's t), of the
    finite values. ``{"n", "mean", "lo", "hi", "sd"}``; with fewer than 2 values the
    interval is NaN."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": math.nan, "lo": math.nan, "hi": math.nan, "sd": math.nan}
    mean = float(x.mean())
    if n < 2:
        return {"n": 1, "mean": mean, "lo": math.nan, "hi": math.nan, "sd": math.nan}
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(1 - alpha / 2, n - 1)) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "lo": mean - half, "hi": mean + half, "sd": sd}


def paired(a, b, alpha: float = ALPHA) -> dict:
    """The paired comparison of ``a`` and ``b`` (same seeds, same order; pairs where either
    is missing are dropped): the mean difference ``a - b`` with its interval, the relative
    difference (of the means), the paired t-test's and the Wilcoxon signed-rank test's p."""
    pairs = [(x, y) for x, y in zip(a, b) if x is not None and y is not None
             and math.isfinite(x) and math.isfinite(y)]
    d = np.array([x - y for x, y in pairs], dtype=float)
    out = {"n": len(d), **{f"diff_{k}": v for k, v in mean_ci(d, alpha).items() if k != "n"},
           "p_t": math.nan, "p_wilcoxon": math.nan, "relative": math.nan}
    if len(d) >= 2:
        mean_b = float(np.mean([y for _, y in pairs]))
        out["relative"] = float(d.mean() / mean_b) if mean_b else math.nan
        if np.all(d == 0):
            out["p_t"] = out["p_wilcoxon"] = 1.0
        else:
            with warnings.catch_warnings():  # near-identical pairs: scipy's precision note
                warnings.simplefilter("ignore", RuntimeWarning)
                out["p_t"] = float(stats.ttest_rel([x for x, _ in pairs],
                                                   [y for _, y in pairs]).pvalue)
                out["p_wilcoxon"] = float(stats.wilcoxon(d).pvalue)
    return out


def holm(pvalues: list[float], alpha: float = ALPHA) -> list[bool]:
    """Holm-Bonferroni: which of ``pvalues`` are significant at family-wise level
    ``alpha`` (NaN: never)."""
    order = sorted((p, i) for i, p in enumerate(pvalues) if math.isfinite(p))
    significant = [False] * len(pvalues)
    m = len(order)
    for rank, (p, i) in enumerate(order):
        if p > alpha / (m - rank):
            break
        significant[i] = True
    return significant


def verdict(comparison: dict, significant: bool) -> str:
    """``better`` / ``worse`` (a lower metric is better) or ``tie``: a difference counts
    only when significant and its interval excludes zero."""
    lo, hi = comparison.get("diff_lo", math.nan), comparison.get("diff_hi", math.nan)
    if not significant or not (math.isfinite(lo) and math.isfinite(hi)):
        return "tie"
    if hi < 0:
        return "better"
    if lo > 0:
        return "worse"
    return "tie"
