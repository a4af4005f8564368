"""The statistics of the validation: the regression of feedback on reference (Eqs 5.2-5.4) and
Student's t-test of two campaigns (Eqs 6.21-6.22, Section 6.4).  Re-exported by :mod:`tuken.epa`."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["RegressionResult", "regression", "slope_contributions", "TTestResult", "pooled_t_test",
           "pooled_t_test_samples"]


# --------------------------------------------------------------------------------------
# regression
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RegressionResult:
    """Least-squares line y = m x + b of feedback y on reference x (Eq 5.2).

    ``se`` is the standard error of estimate (Eq 5.4 with the divisor given by ``se_dof``),
    ``r2`` the coefficient of determination.
    """

    m: float
    b: float
    se: float
    r2: float
    n: int
    se_dof: str = "n-1"

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            ``m``, ``b``, ``se``, ``r2``, ``n``, ``se_dof``.
        """
        return {"m": self.m, "b": self.b, "se": self.se, "r2": self.r2, "n": self.n, "se_dof": self.se_dof}


def regression(x, y, *, se_dof: str = "n-1") -> RegressionResult:
    """Regression line of feedback ``y`` on reference ``x`` with SE and r² (Eqs 5.2-5.4).

    SE = sqrt(Σ (y_i - (m x_i + b))² / (n - 1)) as Eq 5.4 prints it; ``se_dof="n-2"`` gives the
    usual unbiased standard error of estimate used by 40 CFR 1065.602(j).

    r² is the coefficient of determination
    r² = [Σ (x-x̄)(y-ȳ)]² / (Σ (x-x̄)² · Σ (y-ȳ)²).
    Eq 5.3 as printed puts the product of squares *inside one sum*, Σ (x-x̄)²(y-ȳ)², which is not
    the coefficient of determination (it is not even dimensionless-bounded by 1); that is a misprint,
    and this function implements the correct form.

    A constant feedback (Σ (y-ȳ)² = 0) has no correlation with the reference: r² = 0 (it
    fails the r² limit; it was 1, a pass, before).

    Parameters
    ----------
    x, y : array_like
        Reference and feedback, one-dimensional, equal lengths, at least 3 points.
    se_dof : str
        ``"n-1"`` (Eq 5.4) or ``"n-2"``.

    Returns
    -------
    RegressionResult

    Raises
    ------
    ValueError
        For fewer than 3 points, unequal lengths, input that is not one-dimensional, NaN or
        infinite values, or a constant reference.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or y.ndim != 1:
        raise ValueError(f"regression needs one-dimensional x and y, got shapes {x.shape} and {y.shape}")
    if x.shape != y.shape:
        raise ValueError(f"x and y differ in length ({x.size} vs {y.size})")
    n = x.size
    if n < 3:
        raise ValueError("regression needs at least 3 points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("regression input contains NaN or infinite values")
    big = f"regression overflows in double precision (values up to {max(np.max(np.abs(x)), np.max(np.abs(y))):.3g}); " \
          "rescale x and y"
    try:
        with np.errstate(over="raise", invalid="raise"):
            dx = x - x.mean()
            dy = y - y.mean()
            sxx = float(dx @ dx)
            syy = float(dy @ dy)
            sxy = float(dx @ dy)
            if sxx == 0.0:
                raise ValueError("the reference x is constant: no regression line exists")
            m = sxy / sxx
            b = float(y.mean() - m * x.mean())
            resid = y - (m * x + b)
            ss = float(resid @ resid)
    except FloatingPointError:
        raise ValueError(big) from None
    if not all(math.isfinite(v) for v in (sxx, syy, sxy, m, b, ss)):
        raise ValueError(big)
    if se_dof == "n-1":
        dof = n - 1
    elif se_dof == "n-2":
        dof = n - 2
    else:
        raise ValueError("se_dof must be 'n-1' (Eq 5.4) or 'n-2'")
    se = math.sqrt(ss / dof)
    r2 = (sxy * sxy) / (sxx * syy) if syy > 0 else 0.0
    return RegressionResult(m=m, b=b, se=se, r2=r2, n=n, se_dof=se_dof)



def slope_contributions(x, y) -> np.ndarray:
    """Each record's share of the regression slope's distance from 1 (Eq 5.2).

    With ``Sxx = sum (x_i - x_mean)^2`` the least-squares slope of ``y`` on ``x`` is
    ``m = sum (x_i - x_mean) y_i / Sxx`` and ``1 = sum (x_i - x_mean) x_i / Sxx``, so

        m - 1 = sum_i c_i,    c_i = (x_i - x_mean) (y_i - x_i) / Sxx

    exactly.  A record lowers the slope when its feedback falls short of a reference above
    the mean, or overshoots one below it.  Summing ``c`` over groups of records (motoring,
    speed ramps, high speed ...) shows where a slope below 1 comes from.

    Parameters
    ----------
    x, y : array_like
        Reference and feedback.

    Returns
    -------
    numpy.ndarray
        ``c``, one value per record.

    Raises
    ------
    ValueError
        Like :func:`regression`.
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y differ in length ({x.size} vs {y.size})")
    if x.size < 3:
        raise ValueError("regression needs at least 3 points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("x and y must be finite")
    xc = x - x.mean()
    sxx = float(xc @ xc)
    if sxx == 0:
        raise ValueError("the reference is constant: no regression line")
    return xc * (y - x) / sxx


# --------------------------------------------------------------------------------------
# Student's t-test (Eqs 6.21-6.22)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TTestResult:
    """Pooled two-sample t statistic (Eqs 6.21-6.22) with its two-sided p-value."""

    t: float
    sigma_d: float
    dof: int
    p_value: float

    def significant(self, alpha: float = 0.10) -> bool:
        """Whether the difference is significant (two-sided).

        Parameters
        ----------
        alpha : float
            Level; Section 6.4 compares at ten per cent.

        Returns
        -------
        bool
        """
        return self.p_value < alpha

    def critical_t(self, alpha: float = 0.10) -> float:
        """The two-sided critical value of Student's t at ``dof`` degrees of freedom.

        Parameters
        ----------
        alpha : float
            Level.

        Returns
        -------
        float
        """
        return float(stats.t.ppf(1 - alpha / 2, self.dof))


def pooled_t_test(mean1: float, sd1: float, n1: int, mean2: float, sd2: float, n2: int) -> TTestResult:
    """Student's t of two means, ``t = |x̄1 - x̄2| / σ_d``, with the pooled σ_d of Eq 6.22.

    σ_d = sqrt( (σ1²(n1-1) + σ2²(n2-1)) / (n1+n2-2) · (n1+n2)/(n1 n2) ),  dof = n1+n2-2 (Eq 6.21).

    Parameters
    ----------
    mean1, sd1 : float
        Mean and sample standard deviation (divisor n-1) of group 1.
    n1 : int
        Its size (at least 2).
    mean2, sd2, n2
        The same for group 2.

    Returns
    -------
    TTestResult
        ``t``, ``sigma_d``, ``dof`` and the two-sided ``p_value``.

    Raises
    ------
    ValueError
        For a non-finite mean or SD, a negative SD, or a group smaller than 2.
    """
    for name, v in (("mean1", mean1), ("sd1", sd1), ("mean2", mean2), ("sd2", sd2)):
        if not math.isfinite(v):
            raise ValueError(f"pooled_t_test: {name} is {v!r}; means and standard deviations must be finite")
    if n1 < 2 or n2 < 2:
        raise ValueError("each group needs at least two samples")
    if sd1 < 0 or sd2 < 0:
        raise ValueError("standard deviations must not be negative")
    dof = n1 + n2 - 2
    pooled = (sd1 ** 2 * (n1 - 1) + sd2 ** 2 * (n2 - 1)) / dof
    sigma_d = math.sqrt(pooled * (n1 + n2) / (n1 * n2))
    diff = abs(mean1 - mean2)
    if sigma_d == 0:
        t = 0.0 if diff == 0 else math.inf
    else:
        t = diff / sigma_d
    p = float(2 * stats.t.sf(t, dof)) if math.isfinite(t) else 0.0
    return TTestResult(t=t, sigma_d=sigma_d, dof=dof, p_value=p)


def pooled_t_test_samples(a: Sequence[float], b: Sequence[float]) -> TTestResult:
    """Eqs 6.21-6.22 from raw samples (sample standard deviations, ddof=1).

    Parameters
    ----------
    a, b : sequence of float
        The two groups.

    Returns
    -------
    TTestResult
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return pooled_t_test(float(a.mean()), float(a.std(ddof=1)), a.size,
                         float(b.mean()), float(b.std(ddof=1)), b.size)
