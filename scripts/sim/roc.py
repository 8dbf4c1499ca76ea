"""ROC AUC of a score against binary outcomes, with DeLong's standard error (numpy only).

AUC = P(score of a success > score of a failure) + 0.5 P(equal): the Mann-Whitney U statistic
divided by (successes x failures); ties count one half, so a constant score has AUC 0.5.
The variance is DeLong, DeLong & Clarke-Pearson (Biometrics 44, 1988):
var = var(V10) / m + var(V01) / n, with V10_i the AUC of success i against every failure and
V01_j that of every success against failure j (m successes, n failures).
"""

from __future__ import annotations

import math

import numpy as np


def _psi(pos: np.ndarray, neg: np.ndarray) -> np.ndarray:
    """(m, n) matrix: 1 where pos_i > neg_j, 0.5 where equal, 0 where less."""
    p, q = pos[:, None], neg[None, :]      # compared, not subtracted: -inf ties with -inf
    return (p > q).astype(float) + 0.5 * (p == q)


def auc(scores, outcomes):
    """{"auc", "se", "n", "positives"}: AUC of `scores` (higher = predicted success; -inf is
    the worst value) against the booleans `outcomes`; auc and se are None without both
    classes, se is None with a single member of a class."""
    s = np.asarray(scores, float)
    y = np.asarray(outcomes, bool)
    if s.shape != y.shape:
        raise ValueError(f"{s.shape} scores for {y.shape} outcomes")
    if np.isnan(s).any():
        raise ValueError("a score is NaN: map it to -inf (the worst value) first")
    pos, neg = s[y], s[~y]
    out = {"auc": None, "se": None, "n": int(len(s)), "positives": int(len(pos))}
    if len(pos) == 0 or len(neg) == 0:
        return out
    psi = _psi(pos, neg)
    a = float(psi.mean())
    out["auc"] = a
    if len(pos) > 1 and len(neg) > 1:
        v10 = psi.mean(axis=1)
        v01 = psi.mean(axis=0)
        var = v10.var(ddof=1) / len(pos) + v01.var(ddof=1) / len(neg)
        out["se"] = math.sqrt(max(var, 0.0))
    return out
