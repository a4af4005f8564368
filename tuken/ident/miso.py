"""Streaming MISO estimator of the continuous adaptive regulator (Eqs A.25-A.28, PROGRAM ENGINE).

Model (Eq 4.35 structure)::

    T_L'' + a1 T_L' + a2 T_L = b1 u(t - T_f) + c1 S_ref(t - T_d),   theta = [a1, a2, b1, c1]

Per 50 Hz sample the listing (i) filters torque, throttle command and speed-reference
change through the Poisson chain (ZOH constants ``bf1 .. at3``, lam = 1), (ii) forms the
Eq A.28 regression, (iii) computes Ydstie's forgetting factor (``forget``, sigma = 0.5,
lam_min = 0.95) and (iv) updates a U-D RLS (``rud``, P(0) = 1e6 I).  The caller passes the
*delayed* inputs (the listing uses the commands of two 0.2 s control periods earlier,
i.e. T_f = T_d = 0.4 s).

Differences from the listing, by default (each switchable):

* ``listing_forget=False``: w = phi^T P phi is computed from the U-D factors correctly;
  ``True`` reproduces ``forget``'s row-packed indexing of U (finding F-forget).
* ``min_excitation=None``: the listing skips the update when |u + S| < 20 or the torque
  deviation < 20 (``if(abs(ut+us).lt.20.) go to 4``, ``if(bb.lt.20.0) go to 4``); pass
  ``min_excitation=20.0`` for that gate.
* The range checks that reset theta to Eq 4.35 (all parameters in [2, 7], damping in
  [0.7, 1.2]) are regulator logic, not estimation; see :meth:`MISOEstimator.in_listing_range`.
"""
from __future__ import annotations

import numpy as np

from .models import miso_regression
from .pmf import PoissonFilterChain
from .rls import UDRLS, forget_listing, ydstie_forgetting

__all__ = ["MISOEstimator", "EQ_4_35_THETA"]

#: Eq 4.35 (printed): a1, a2, b1, c1 of the pre-identified second-order MISO model.
EQ_4_35_THETA = (3.76, 4.34, 5.55, 4.15)


class MISOEstimator:
    """Sample-by-sample PMF + U-D RLS + Ydstie forgetting for the MISO model (Eq A.28).

    ``update(torque, throttle, speed_ref)`` takes the baseline-removed torque and the
    (delayed) throttle and speed-reference deviations and returns theta = [a1, a2, b_u, b_s].

    Parameters
    ----------
    h : float
        Sampling period [s] (0.02 s, 50 Hz).
    lam_pmf : float
        Poisson filter pole [rad/s] (1.0).
    p0 : float
        Initial covariance P(0) = p0 I (1e6, the listing's ENGINE).
    theta0 : array_like, optional
        Initial estimate (zeros, ENGINE).
    sigma : float
        Ydstie's sigma_o (0.5).
    lam_min : float
        Lower clamp of the forgetting factor (0.95).
    forgetting : "ydstie" or float
        Variable forgetting (Eqs 5.33-5.35) or a constant in (0, 1].
    listing_forget : bool
        Use the listing's ``forget`` quadratic form (:func:`~tuken.ident.forget_listing`).
    min_excitation : float, optional
        Module docstring.
    output_hold : {"zoh", "foh"}
        Hold of the torque moments: ``"zoh"`` as the listing, ``"foh"`` removes the ~h/2
        lag bias.

    Attributes
    ----------
    theta, P : ndarray
        Estimate and covariance.
    lam : float
        Last forgetting factor.
    n_updates, n_rejected : int
        Updates made; samples with a NaN/infinite value (the filters are fed the last
        finite values instead and the estimator is not updated, so one bad sample never
        makes ``theta`` NaN).

    Examples
    --------
    >>> est = MISOEstimator(forgetting=1.0)
    >>> for k in range(3):
    ...     theta = est.update(0.0, 1.0, 0.0)
    >>> theta.shape, est.n_updates
    ((4,), 3)
    """

    def __init__(self, h: float = 0.02, lam_pmf: float = 1.0, p0: float = 1e6, theta0=None,
                 sigma: float = 0.5, lam_min: float = 0.95, forgetting="ydstie", listing_forget: bool = False,
                 min_excitation: float | None = None, output_hold: str = "zoh"):
        if forgetting != "ydstie" and not (isinstance(forgetting, (int, float)) and 0 < forgetting <= 1):
            raise ValueError(f"forgetting must be 'ydstie' or a number in (0, 1], got {forgetting!r}")
        self._chains = [PoissonFilterChain(h, lam_pmf, 2, output_hold)] + [
            PoissonFilterChain(h, lam_pmf, 2, "zoh") for _ in range(2)]
        self.lam_pmf = lam_pmf
        self.rls = UDRLS(4, p0=p0, theta0=theta0)
        self.sigma, self.lam_min = sigma, lam_min
        self.forgetting, self.listing_forget = forgetting, listing_forget
        self.min_excitation = min_excitation
        self.lam = 1.0
        self.n_updates = 0
        self.n_rejected = 0
        self._last = (0.0, 0.0, 0.0)

    @property
    def theta(self) -> np.ndarray:
        return self.rls.theta

    @property
    def P(self) -> np.ndarray:
        return self.rls.P

    def regression(self, torque, throttle, speed_ref):
        """Advance the filters; return ``(target, phi)`` of Eq A.28 at this sample."""
        ym, um, sm = (c.update(v)[:, None] for c, v in zip(self._chains, (torque, throttle, speed_ref)))
        target, Phi = miso_regression(ym, um, sm, self.lam_pmf)
        return float(target[0]), Phi[0]

    def update(self, torque: float, throttle: float, speed_ref: float) -> np.ndarray:
        vals = (float(torque), float(throttle), float(speed_ref))
        if not all(np.isfinite(v) for v in vals):
            self.n_rejected += 1            # hold the last finite sample, skip the update
            self.regression(*self._last)
            return self.theta
        self._last = vals
        target, phi = self.regression(torque, throttle, speed_ref)
        if self.min_excitation is not None and (abs(throttle + speed_ref) < self.min_excitation
                                                or torque < self.min_excitation):
            return self.theta
        if self.forgetting == "ydstie":
            if self.listing_forget:
                diag, ofdiag = self.rls.packed()
                lam, _ = forget_listing(phi, self.rls.theta, diag, ofdiag, self.sigma, self.lam_min, target)
            else:
                err = self.rls.prediction_error(phi, target)
                lam = ydstie_forgetting(err, self.rls.quadratic_form(phi), self.sigma, self.lam_min)
        else:
            lam = float(self.forgetting)
        self.lam = float(min(lam, 1.0))
        self.rls.update(phi, target, lam=self.lam)
        self.n_updates += 1
        return self.theta

    @staticmethod
    def in_listing_range(theta) -> bool:
        """The ENGINE listing's acceptance test: every parameter in [2, 7] and
        0.7 <= a1 / (2 sqrt(a2)) <= 1.2; otherwise it resets to :data:`EQ_4_35_THETA`."""
        th = np.asarray(theta, dtype=float)
        if np.any(th < 2.0) or np.any(th > 7.0):
            return False
        z = th[0] / (2.0 * np.sqrt(th[1]))
        return bool(0.7 <= z <= 1.2)
