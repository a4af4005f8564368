"""Adaptive regulator with continuous update of process and controller parameters
(Sections 4.4.3, 4.5, 5.3.2, 5.5.2, 5.6, 6.3; Fortran ``PROGRAM ENGINE``).

Model (Eq 4.35 structure): one second-order denominator shared by the two inputs,
``y'' + th1 y' + th2 y = th3 u(t - 0.4) + th4 (-s)(t - 0.4)``, ``y`` the load torque
(deviation from the idle average ``AVE``), ``u`` the actuator command, ``s`` the
speed-reference change.  Control period 0.2 s (5 Hz) with the 0.4 s delay = 2 periods;
inside each period ten reads at 50 Hz drive the estimator:

* Poisson-moment filters ``1/(s+1)^k``, k = 1, 2, 3 (lambda = 1, ZOH at 0.02 s: the
  listing's ``bf1``/``af1``, ``bs*``/``as*``, ``bt*``/``at*``) of ``y``, and the third
  moments of the delayed ``u`` and ``-s``; regression
  ``f0 - 2 f1 + f2 = th1 (f2 - f1) - th2 f2 + th3 M3{u} + th4 M3{-s}``;
* U-D factorised least squares (Bierman-Thornton, ``rud``) with Ydstie's variable
  forgetting (Eqs 5.33-5.35, sigma_0 = 0.5, clamped at 0.95 as ``forget``), P(0) = 1e6 I;
* estimation paused when the excitation is low (``|u + (-s)| < 20`` or
  ``|y| < 20`` ft-lb, the listing's thresholds) or the prediction error is small;
* parameter checks: any ``th_i`` outside [2, 7] or a damping ratio
  ``th1/(2 sqrt th2)`` outside [0.7, 1.2] resets the estimate to Eq 4.35
  ``(3.76, 4.34, 5.55, 4.15)`` (Section 5.6);
* every control period after the first ``design_after_s`` (20 s in the listing) the
  controller is redesigned from the estimate: ZOH model at 0.2 s (``convert1``),
  pole placement with integrator, no zero cancellation, observer at the desired pole
  (``control2i``); a process zero outside the unit circle switches to the safe
  controller and safe feedforward of Eqs 5.23-5.25 and 5.31 (computed here from
  Eq 4.35, as the text says they were);
* feedforward ``C_d = B_d/B`` (perfect cancellation, Section 5.5.2).

Where this differs from the listing (recorded in ``book/findings/findings_strategies.md``):

* Ydstie's ``w = phi^T P phi`` is computed from the U-D factors correctly; the
  listing's ``forget`` indexes the packed U wrongly for n = 4 (see ``tuken.ident``);
* the ten estimator reads are spaced 0.02 s apart; in the listing the ``kk`` loop has
  no wait (the wait for 0.2*IJ is outside it), so the ten reads come in one burst
  although the filter coefficients assume 0.02 s;
* the excitation test uses ``|y|`` where the listing tests the signed ``bb < 20``
  (which also pauses estimation for every negative torque deviation);
* the text's Section 5.5.2 says the safe feedforward is used when a zero lies *inside*
  the unit circle; the listing (and sense) use it when the zero ``-b2/b1`` lies outside;
* the RS-232 work-around (command changes below 5 counts are not made, ``CON1`` and
  ``DIS`` held) is on only with ``serial_loss=True``, which also asks the cell to lose
  small commands as the 1991 serial line did (Table 6.12 conditions).
"""
from __future__ import annotations

import cmath
import math

from tuken.cell import Measurement

from ..ident.rls import ud_quadratic_form, ud_update
from .base import ENGINE_LIMITS, Action, RSTLaw, Strategy, Timing

__all__ = ["AdaptiveRegulator", "THETA_EQ_4_35", "zoh2", "control2i", "PoissonMoments", "UDEstimator",
           "safe_design"]

#: Eq 4.35 / the listing's fallback: (th1, th2, th3, th4) = (a1, a2, b_throttle, b_speed)
THETA_EQ_4_35 = (3.76, 4.34, 5.55, 4.15)


# --------------------------------------------------------------------------------------
# plain-float design pieces (run every 0.2 s)
# --------------------------------------------------------------------------------------
def zoh2(a1: float, a2: float, b: float, h: float):
    """ZOH sampling of ``b/(s^2 + a1 s + a2)`` (Fortran ``convert1``).

    Returns ``(b1, b2, ad1, ad2)`` of ``(b1 z + b2)/(z^2 + ad1 z + ad2)``.  Plain floats;
    a repeated pole is moved apart by a relative 1e-7 (error far below 1e-6).

    Parameters
    ----------
    a1, a2, b : float
        The continuous model.
    h : float
        Sampling period (s).
    """
    disc = a1 * a1 - 4.0 * a2
    if abs(disc) < 1e-7 * max(1.0, a1 * a1):
        disc = 1e-7 * max(1.0, a1 * a1)
    sq = cmath.sqrt(disc)
    p1 = (-a1 + sq) / 2.0
    p2 = (-a1 - sq) / 2.0
    if p1 == 0 or p2 == 0:
        raise ValueError("zoh2: a pole at s = 0 (a2 = 0)")
    e1, e2 = cmath.exp(p1 * h), cmath.exp(p2 * h)
    d = p1 - p2
    b1 = b * (-(e1 + e2) / (p1 * p2) - (1 + e2) / (p1 * d) + (1 + e1) / (p2 * d))
    b2 = b * (e1 * e2 / (p1 * p2) + e2 / (p1 * d) - e1 / (p2 * d))
    return b1.real, b2.real, -(e1 + e2).real, (e1 * e2).real


def _solve4(M, v):
    """Gaussian elimination with partial pivoting, 4x4, plain floats."""
    n = 4
    A = [row[:] + [v[i]] for i, row in enumerate(M)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(A[r][c]))
        if abs(A[p][c]) < 1e-14:
            raise ArithmeticError("singular Diophantine system (common factor of A(z-1) and B)")
        A[c], A[p] = A[p], A[c]
        for r in range(c + 1, n):
            f = A[r][c] / A[c][c]
            if f:
                for k in range(c, n + 1):
                    A[r][k] -= f * A[c][k]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (A[r][n] - sum(A[r][k] * x[k] for k in range(r + 1, n))) / A[r][r]
    return x


def control2i(b1: float, b2: float, ad1: float, ad2: float, a: float):
    """Pole placement for ``(b1 z + b2)/(z^2 + ad1 z + ad2)`` with integrator, no zero
    cancellation, observer at the desired pole (Fortran ``control2i``; Eqs 5.15-5.22).

    Solves ``(z^2+ad1 z+ad2)(z-1)(z+r) + (b1 z+b2)(s0 z^2+s1 z+s2) = (z-a)^4`` and
    returns ``R, S, T`` (lists, descending powers): ``R = (z-1)(z+r)``,
    ``T = (1-a)^2/(b1+b2) (z-a)^2``.

    Parameters
    ----------
    b1, b2, ad1, ad2 : float
        The discrete plant.
    a : float
        Desired pole ``exp(-h/tau)``.

    Raises
    ------
    ArithmeticError
        For a singular Diophantine system or ``B(1) = 0``.

    Returns
    -------
    (list, list, list)
        ``R``, ``S``, ``T``.
    """
    c1, c2, c3 = ad1 - 1.0, ad2 - ad1, -ad2
    d1, d2, d3, d4 = -4 * a, 6 * a * a, -4 * a ** 3, a ** 4
    M = [[1.0, b1, 0.0, 0.0],
         [c1, b2, b1, 0.0],
         [c2, 0.0, b2, b1],
         [c3, 0.0, 0.0, b2]]
    r, s0, s1, s2 = _solve4(M, [d1 - c1, d2 - c2, d3 - c3, d4])
    bsum = b1 + b2
    if bsum == 0:
        raise ArithmeticError("B(1) = 0: no static gain")
    t0 = (1 - a) ** 2 / bsum
    return [1.0, r - 1.0, -r], [s0, s1, s2], [t0, -2 * a * t0, a * a * t0]


def safe_design(h: float = 0.2, tau: float = 0.25, theta=THETA_EQ_4_35):
    """The safe controller and feedforward (Eqs 5.23-5.25, 5.31) computed from Eq 4.35.

    Parameters
    ----------
    h : float
        Control period (s).
    tau : float
        Desired time constant (s).
    theta : sequence of float
        ``(a1, a2, b_throttle, b_speed)`` of Eq 4.35.

    Returns
    -------
    dict
        ``R``, ``S``, ``T``, the Smith model ``b``, ``a`` and the feedforward ``ff_num``,
        ``ff_den`` (lists).
    """
    b1, b2, ad1, ad2 = zoh2(theta[0], theta[1], theta[2], h)
    bd1, bd2, _, _ = zoh2(theta[0], theta[1], theta[3], h)
    R, S, T = control2i(b1, b2, ad1, ad2, math.exp(-h / tau))
    return {"R": R, "S": S, "T": T, "b": [b1, b2], "a": [1.0, ad1, ad2],
            "ff_num": [bd1, bd2], "ff_den": [b1, b2]}


def _listing_safe(tau: float = 0.25):
    """The safe controller and feedforward ENGINE uses (``tuken.design.safe_controller``
    and ``safe_feedforward``: the listing's constants b = (0.0879, 0.0684),
    a = (-1.3509, 0.4711)), as plain lists."""
    from tuken.design import safe_controller, safe_feedforward
    sc = safe_controller("engine", tau=tau)
    ff = safe_feedforward("engine")
    return {"R": [float(v) for v in sc.R], "S": [float(v) for v in sc.S],
            "T": [float(v) for v in sc.T], "b": [float(v) for v in sc.b],
            "a": [float(v) for v in sc.a], "ff_num": [float(v) for v in ff.num],
            "ff_den": [float(v) for v in ff.den]}


# --------------------------------------------------------------------------------------
# plain-float estimator pieces (run at 50 Hz)
# --------------------------------------------------------------------------------------
class PoissonMoments:
    """Cascade ``1/(s+lam)^k``, k = 1..3, ZOH at ``h`` (the listing's ``f0, f1, f2``).

    ``update(x)`` takes the new sample and returns ``(m1, m2, m3)`` driven by the
    *previous* samples (the listing's ``bf1*bb(kk-1) - af1*f0(kk-1)``: one sample of
    transport in each filter, as the ZOH discretisation of a strictly proper filter has).
    Implemented as the three listing filters (first, second and third order, each fed by
    the input) rather than a chain, so that it reproduces the listing's coefficients.

    Parameters
    ----------
    h : float
        Sampling period (s).
    lam : float
        Poisson filter pole (rad/s).
    """

    def __init__(self, h: float = 0.02, lam: float = 1.0):
        import numpy as np
        from scipy import signal
        self.h, self.lam = float(h), float(lam)
        co = []
        for k in (1, 2, 3):
            num = [lam ** k]
            den = np.poly([-lam] * k)
            bz, az, _ = signal.cont2discrete((num, den), h, method="zoh")
            bz = np.atleast_1d(np.squeeze(bz))
            co.append(([float(v) for v in bz[1:]], [float(v) for v in az[1:]]))
        self.co = co
        self.reset()

    def reset(self):
        self.x = [0.0, 0.0, 0.0]              # x(k-1), x(k-2), x(k-3)
        self.y = [[0.0] * 3 for _ in range(3)]

    def update(self, x: float):
        """Parameters
        ----------
        x : float
            The new sample.

        Returns
        -------
        list of float
            ``[m1, m2, m3]``.
        """
        xs = self.x
        out = []
        for k, (b, a) in enumerate(self.co):
            yk = self.y[k]
            v = 0.0
            for i, c in enumerate(b):
                v += c * xs[i]
            for i, c in enumerate(a):
                v -= c * yk[i]
            yk.pop()
            yk.insert(0, v)
            out.append(v)
        xs.pop()
        xs.insert(0, float(x))
        return out


class UDEstimator:
    """Bierman-Thornton U-D least squares (``rud``, via :func:`tuken.ident.rls.ud_update`) with
    Ydstie's forgetting (Eqs 5.33-5.35) computed from the factors: ``w = phi^T P phi``.

    Holds its factors as plain lists, because the adaptive regulator updates it 50 times per
    second and resets its parameters on a fallback; equals :class:`tuken.ident.UDRLS`
    (``form="rud"``) step by step (tested).

    Parameters
    ----------
    n : int
        Number of parameters.
    p0 : float
        Initial covariance ``P(0) = p0 I``.
    theta0 : sequence of float, optional
        Initial parameters (default zeros).
    sigma : float
        Ydstie's ``sigma`` (Eq 5.35).
    lam_min : float or None
        Lower bound of the forgetting factor.
    """

    def __init__(self, n: int, p0: float = 1e6, theta0=None, sigma: float = 0.5, lam_min: float = 0.95):
        self.n = n
        self.D = [float(p0)] * n
        self.U = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        self.theta = [0.0] * n if theta0 is None else [float(v) for v in theta0]
        self.sigma, self.lam_min = float(sigma), lam_min
        self.lam = 1.0

    def quadratic_form(self, phi) -> float:
        """Parameters
        ----------
        phi : sequence of float
            Regressor.

        Returns
        -------
        float
            ``phi^T P phi``.
        """
        return ud_quadratic_form(self.U, self.D, phi)

    def error(self, phi, y) -> float:
        """Parameters
        ----------
        phi : sequence of float
            Regressor.
        y : float
            Output.

        Returns
        -------
        float
            The prediction error ``y - theta^T phi``.
        """
        return y - sum(t * p for t, p in zip(self.theta, phi))

    def forgetting(self, phi, err) -> float:
        """Parameters
        ----------
        phi : sequence of float
            Regressor.
        err : float
            Prediction error.

        Returns
        -------
        float
            Ydstie's forgetting factor (Eqs 5.33-5.35), at least ``lam_min``.
        """
        w = self.quadratic_form(phi)
        nk = 1.0 - w - err * err / self.sigma
        lam = 0.5 * (nk + math.sqrt(nk * nk + 4.0 * w))
        if self.lam_min is not None and lam < self.lam_min:
            lam = self.lam_min
        return lam

    def update(self, phi, y, lam: float = 1.0) -> float:
        """Parameters
        ----------
        phi : sequence of float
            Regressor.
        y : float
            Output.
        lam : float
            Forgetting factor.

        Returns
        -------
        float
            The prediction error before the update.
        """
        err = y - sum(t * p for t, p in zip(self.theta, phi))
        ud_update(self.U, self.D, self.theta, phi, err, lam)
        self.lam = lam
        return err


# --------------------------------------------------------------------------------------
# the strategy
# --------------------------------------------------------------------------------------
class AdaptiveRegulator(Strategy):
    """Continuous adaptive regulator (``PROGRAM ENGINE``).

    Parameters
    ----------
    sigma0 : Ydstie's tuning constant (0.5).
    lam_min : lower clamp of the forgetting factor (listing 0.95; None = bare Eq 5.33).
    forgetting : ``"ydstie"`` or a constant factor (Section 6.3 also tried 0.975, 0.99, 0.999).
    p0 : initial covariance (listing 1e6).
    tau : desired closed-loop time constant (0.25 s).
    design_after_s : redesign from the estimates only after this time (listing: 20 s).
    excitation_min : pause estimation when ``|u + (-s)|`` (delayed inputs, counts + rpm)
        or ``|y|`` (ft-lb) is below it (listing: 20).
    error_min : pause estimation when the a-priori error is below it (0: off).
    param_range, damping_range : the Section 5.6 checks ([2, 7], [0.7, 1.2]).
    serial_loss : reproduce Table 6.12's conditions: the cell loses commands below 5
        counts and the controller holds changes below 5 counts (Section 5.6).
    antiwindup : Section 5.6's anti-reset windup (True) or none.
    """

    name = "adaptive"
    limits = ENGINE_LIMITS
    H = 0.2
    DELAY_PERIODS = 2
    READS = 10

    def __init__(self, sigma0: float = 0.5, lam_min: float | None = 0.95, forgetting="ydstie",
                 p0: float = 1e6, tau: float = 0.25, design_after_s: float = 20.0,
                 excitation_min: float = 20.0, error_min: float = 0.0,
                 param_range=(2.0, 7.0), damping_range=(0.7, 1.2), serial_loss: bool = False,
                 antiwindup: bool = True):
        super().__init__()
        if not sigma0 > 0:
            raise ValueError("sigma0 must be positive")
        if forgetting != "ydstie" and not (isinstance(forgetting, (int, float)) and 0 < forgetting <= 1):
            raise ValueError("forgetting must be 'ydstie' or a constant in (0, 1]")
        self.sigma0, self.lam_min, self.forgetting = float(sigma0), lam_min, forgetting
        self.p0, self.tau, self.design_after_s = float(p0), float(tau), float(design_after_s)
        self.excitation_min, self.error_min = float(excitation_min), float(error_min)
        self.param_range, self.damping_range = tuple(param_range), tuple(damping_range)
        self.serial_loss = bool(serial_loss)
        self.serial_small_command_loss = self.serial_loss
        self.antiwindup = bool(antiwindup)

    def prepare(self, cell, rng=None) -> None:
        """No step tests: the model structure and delay are fixed (Section 4.5).

        Parameters
        ----------
        cell : tuken.cell.Cell
            The test cell.
        rng : numpy.random.Generator, optional
            Unused (the preparation is deterministic given the cell).
        """
        self.timing = Timing(periods_per_second=5, reads_per_period=self.READS,
                             speed_output_period=self.DELAY_PERIODS, delay_periods=self.DELAY_PERIODS)
        self.safe = _listing_safe(self.tau)
        self.info = {"model": "y'' + th1 y' + th2 y = th3 u(t-0.4) + th4 (-s)(t-0.4)",
                     "theta0": list(THETA_EQ_4_35), "safe": self.safe, "sigma0": self.sigma0,
                     "forgetting": self.forgetting, "serial_loss": self.serial_loss}
        self.prepared = True

    def begin(self, torque0: float, speed0: float) -> None:
        """Parameters
        ----------
        torque0 : float
            The averaged idle torque (``AVE``, ft-lb).
        speed0 : float
            Idle speed (rpm).
        """
        sd = self.safe
        self.ave = float(torque0)
        self.law = RSTLaw(sd["R"], sd["S"], sd["T"], sd["b"], sd["a"], self.DELAY_PERIODS,
                          sd["ff_num"], sd["ff_den"], offset=self.ave, antiwindup=self.antiwindup)
        self.est = UDEstimator(4, self.p0, THETA_EQ_4_35, self.sigma0, self.lam_min)
        self.fy = PoissonMoments(0.02, 1.0)
        self.fu = PoissonMoments(0.02, 1.0)
        self.fs = PoissonMoments(0.02, 1.0)
        self.a_pole = math.exp(-self.H / self.tau)
        self.cmd_hist = [0.0, 0.0, 0.0]     # u of this period, one ago, two ago
        self.s_hist = [0.0, 0.0, 0.0]       # -de, same
        self.t_start = None
        self.n_updates = 0
        self.n_resets = 0
        self.n_safe = 0
        self.using_safe = True
        self._reset_reason = ""

    # ---- per control period
    def _design(self):
        th = self.est.theta
        b1, b2, ad1, ad2 = zoh2(th[0], th[1], th[2], self.H)
        if abs(b2) > abs(b1):
            return None, f"process zero {-b2 / b1:.3f} outside the unit circle: safe controller"
        bd1, bd2, _, _ = zoh2(th[0], th[1], th[3], self.H)
        R, S, T = control2i(b1, b2, ad1, ad2, self.a_pole)
        return {"R": R, "S": S, "T": T, "b": [b1, b2], "a": [1.0, ad1, ad2],
                "ff_num": [bd1, bd2], "ff_den": [b1, b2]}, ""

    def control(self, sample: Measurement, r: float, de: float, u_prev: float) -> Action:
        """Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        r : float
            Load-torque reference (ft-lb).
        de : float
            Speed-reference change since the cycle start (rpm).
        u_prev : float
            Counts sent since the cycle start.

        Returns
        -------
        Action
        """
        if self.t_start is None:
            self.t_start = sample.t
        fallback = self._reset_reason
        self._reset_reason = ""
        if sample.t - self.t_start >= self.design_after_s:
            try:
                d, why = self._design()
            except (ArithmeticError, ValueError) as exc:
                d, why = None, f"design failed ({exc}): safe controller"
            if d is None:
                d = self.safe
                self.n_safe += 1
                fallback = (fallback + "; " if fallback else "") + why
                self.using_safe = True
            else:
                self.using_safe = False
            self.law.set_coefficients(d["R"], d["S"], d["T"], d["b"], d["a"], None,
                                      d["ff_num"], d["ff_den"])
        blo, bhi = self.limits.bounds(sample.position_v, u_prev, self.c_start)
        u, uu, yhat, em = self.law.step(r, sample.torque_ftlb, de, (blo, bhi))
        if self.serial_loss and abs(u - u_prev) < 5.0:
            # Section 5.6 / ENGINE: a change below 5 counts is not sent; CON1 and DIS held
            self.law.hold()
            u = u_prev
        self.cmd_hist = [u, self.cmd_hist[0], self.cmd_hist[1]]
        self.s_hist = [-de, self.s_hist[0], self.s_hist[1]]
        th = self.est.theta
        params = {"theta1": th[0], "theta2": th[1], "theta3": th[2], "theta4": th[3],
                  "lam": self.est.lam, "safe": 1.0 if self.using_safe else 0.0,
                  "R1": self.law.r[0], "S0": self.law.s[0], "T0": self.law.t[0],
                  "y_hat": yhat, "e_m": em}
        return Action(u=u, u_unlimited=uu, params=params, fallback=fallback)

    # ---- per read (50 Hz)
    def observe(self, sample: Measurement, u: float, de: float) -> None:
        """Parameters
        ----------
        sample : tuken.cell.Measurement
            The read.
        u : float
            Counts sent since the cycle start.
        de : float
            Speed-reference change since the cycle start (rpm).
        """
        y = sample.torque_ftlb - self.ave
        ut = self.cmd_hist[self.DELAY_PERIODS]
        us = self.s_hist[self.DELAY_PERIODS]
        f0, f1, f2 = self.fy.update(y)
        ri2 = self.fu.update(ut)[2]
        si2 = self.fs.update(us)[2]
        ynew = f0 - 2.0 * f1 + f2
        phi = (f2 - f1, -f2, ri2, si2)
        if abs(ut + us) < self.excitation_min or abs(y) < self.excitation_min:
            return
        est = self.est
        err = est.error(phi, ynew)
        if abs(err) < self.error_min:
            return
        lam = est.forgetting(phi, err) if self.forgetting == "ydstie" else float(self.forgetting)
        est.update(phi, ynew, lam)
        self.n_updates += 1
        th = est.theta
        lo, hi = self.param_range
        why = ""
        if any(not (lo <= v <= hi) for v in th):
            why = f"estimate outside [{lo:g}, {hi:g}]"
        else:
            zeta = th[0] / (2.0 * math.sqrt(th[1]))
            if not (self.damping_range[0] <= zeta <= self.damping_range[1]):
                why = f"damping {zeta:.2f} outside [{self.damping_range[0]:g}, {self.damping_range[1]:g}]"
        if why:
            est.theta = list(THETA_EQ_4_35)
            self.n_resets += 1
            if not self._reset_reason:
                self._reset_reason = why + ": parameters reset to Eq 4.35"

    def configuration(self) -> dict:
        """ENGINE's one configuration (see :meth:`Strategy.configuration`).

        Returns
        -------
        dict
        """
        return {"name": "engine", "estimator": "recursive PMF (ENGINE: U-D RLS, Ydstie forgetting, model "
                                               "2 with 0.4 s delay)",
                "tau_s": self.tau, "observer_rule": "pole (control2i: a_o = a)", "models": [2],
                "timing": "5 Hz, KDEL = 2", "serial_loss": self.serial_loss, "modified": []}

    def describe(self) -> dict:
        """Returns
        -------
        dict
            :meth:`Strategy.describe` plus the estimator's and the fallbacks' counts.
        """
        d = super().describe()
        d.update(n_updates=getattr(self, "n_updates", 0), n_resets=getattr(self, "n_resets", 0),
                 n_safe_periods=getattr(self, "n_safe", 0))
        return d
