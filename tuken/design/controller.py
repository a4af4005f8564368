"""Runtime RST controller: ``R(q) u = T(q) r - S(q) y`` sample by sample (Section 5.6).

What one call of :meth:`RSTController.step` does is what one pass of the ONESHOT /
ENGINE control loop does (listing lines ``Y1 = ...`` to ``ISS = ...``):

1. Smith predictor (optional): ``y_hat`` from the delay-free model, mismatch
   ``e_m = y - y_hat(t-k)``. With ``mismatch_path="reference"`` (the listing:
   ``ER2 = TORREF - ER1``, ``T ER3 = S Y``, ``R CON1 = T (ER2 - ER3)``) the law is
   ``R u = T (r - e_m) - S y_hat``; with ``"feedback"`` (Fig. 5.4) it is
   ``R u = T r - S (y_hat + e_m)``. Both are identical when the model is exact.
   The listing computes ``S/T Y`` by a recursive filter (needs stable T); here ``T r``
   and ``S y`` are FIR sums, which is the same law without that restriction.
2. Feedforward (optional): ``u_ff = -Cd(q) d`` for a measured disturbance ``d``
   entering ``y = Gp u + Gd d`` (listing: ``DIS = Cd DE`` with ``DE = -d``).
3. ``u = u_fb + u_ff`` is limited: rate (``|du| <= du_max`` per sample; the listing's
   actuator takes increments ``ISTEP``), absolute (``u_min <= u <= u_max``; the
   listing's ``IMIN``/``IMAX`` keep the actuator position inside 1.40-4.40 V), and an
   optional dead band (ENGINE: increments below 5 counts are not sent, and
   ``CON1``/``DIS`` are held -- Section 5.6's RS-232 work-around).
4. Anti-reset windup:
   ``"conditional"`` -- Section 5.6, "stopping the updating of the integrator when the
   controller output is limited": with ``R = (z-1) R'`` the controller is run as
   ``x(t) = x(t-1) + [T w - S y](t)``, ``R' u = x``; in a step where the output is
   limited and the increment pushes further into the limit, ``x`` is only advanced as
   far as the value that puts the output on the limit (frozen beyond it);
   ``"backcalc"`` -- the polynomial back-calculation of Astrom & Wittenmark:
   ``Aaw u = T w - S y + (Aaw - R) u_applied`` (``Aaw = z^deg R`` by default: the
   applied, limited values replace the computed ones in the R recursion);
   ``"none"`` -- the linear law ignores the limits (the ONESHOT listing: ``ISS``
   records the unclipped command, so its controller states wind up).
5. ``set_coefficients`` changes R, S, T (and the Smith model / feedforward) between
   samples without a bump: signal histories are kept and, for an integrating R, the
   integrator state is re-initialised from the applied inputs so that the output
   continues from its last value (velocity form; the listing's incremental actuator
   does the same).

Finding: the ONESHOT listing itself has no anti-windup code -- the clipping happens on
the increment sent to the actuator while ``ISS = CON1 + DIS`` keeps the unclipped
value, and the Smith model is driven by the unclipped ``CON1``. The anti-windup of
Section 5.6 is therefore not in the listed program.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from tuken.design.smith import SmithPredictor
from tuken.poly import as_poly

__all__ = ["RSTController", "LoopSimulation", "simulate_loop"]

_H = 32


def _pad_to(p, n):
    p = np.asarray(p, float)
    if len(p) > n:
        raise ValueError(f"polynomial {p} has degree above deg R = {n - 1} (non-causal)")
    return np.pad(p, (n - len(p), 0))


class RSTController:
    """Sample-by-sample RST controller with Smith predictor, feedforward and limits.

    Parameters
    ----------
    R, S, T : array_like
        Controller polynomials (descending powers of z); ``R`` is made monic (S, T
        scaled with it); ``deg S, deg T <= deg R``.
    smith : SmithPredictor or (b, a, delay), optional
        Delay-free model and delay (samples). Without it the controller feeds back y.
    feedforward : (num, den) or FeedforwardDesign, optional
        ``Cd(z)`` applied as ``u_ff = -Cd d`` (plus ``FeedforwardDesign.delay``).
    u_min, u_max : float
        Absolute actuator limits (same units as u).
    du_max : float
        Rate limit: largest change of the applied u per sample.
    deadband : float
        Changes of the applied u smaller than this are not made (ENGINE: 5 counts).
    antiwindup : "conditional" | "backcalc" | "none"
    aw_poly : array_like, optional
        ``Aaw`` for back-calculation (monic, degree deg R, stable). Default ``z^deg R``.
    mismatch_path : "reference" | "feedback"
        Where the Smith mismatch enters (see module docstring).
    u0 : float
        Initial applied control value (controller histories start at equilibrium 0
        deviation around it: the returned ``u`` is ``u0 +`` the law's output).
    max_hold : int or None
        Consecutive non-finite samples held before :meth:`step` raises ValueError
        (default 5; None: hold for ever).

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> ctl = RSTController(d.R, d.S, d.T)
    >>> sim = simulate_loop(ctl, d.b, d.a, 0, np.ones(60), h=0.2)
    >>> round(float(sim.y[-1]), 4)                                   # unit step tracked
    1.0
    """

    def __init__(self, R, S, T, *, smith=None, feedforward=None, u_min=-np.inf,
                 u_max=np.inf, du_max=np.inf, deadband=0.0, antiwindup="conditional",
                 aw_poly=None, mismatch_path="reference", u0: float = 0.0, max_hold: int | None = 5):
        if max_hold is not None and (isinstance(max_hold, bool) or int(max_hold) != max_hold or max_hold < 0):
            raise ValueError(f"max_hold must be a non-negative integer or None, got {max_hold!r}")
        self.max_hold = None if max_hold is None else int(max_hold)
        #: samples held because r, y or d was not finite (total, and in a row)
        self.n_held = 0
        self.consecutive_held = 0
        if antiwindup not in ("conditional", "backcalc", "none"):
            raise ValueError(f"antiwindup must be 'conditional', 'backcalc' or 'none', got {antiwindup!r}")
        if mismatch_path not in ("reference", "feedback"):
            raise ValueError(f"mismatch_path must be 'reference' or 'feedback', got {mismatch_path!r}")
        if not u_min < u_max:
            raise ValueError(f"need u_min < u_max, got {u_min}, {u_max}")
        if not du_max > 0 or not deadband >= 0 or not math.isfinite(deadband):
            raise ValueError(f"du_max must be > 0 and deadband a finite value >= 0, got du_max={du_max!r}, "
                             f"deadband={deadband!r}")
        if not math.isfinite(u0):
            raise ValueError(f"u0 (the operating point) must be finite, got {u0!r}")
        self.u_min, self.u_max = float(u_min), float(u_max)
        self.du_max, self.deadband = float(du_max), float(deadband)
        self.antiwindup = antiwindup
        self.mismatch_path = mismatch_path
        self.u0 = float(u0)
        self._aw_user = aw_poly
        self._w = np.zeros(_H)    # reference-path signal history, [0] = current
        self._y = np.zeros(_H)    # feedback signal history
        self._u = np.zeros(_H)    # past feedback-part u (applied, or unclipped for 'none'); [0] = t-1
        self._ua = np.zeros(_H)   # past applied feedback part (for Smith / backcalc)
        self._d = np.zeros(_H)    # disturbance history
        self._ff = np.zeros(_H)   # past u_ff
        self._x = 0.0
        self._u_applied_prev = self.u0
        self.smith = None
        self._ff_num = self._ff_den = None
        self._ff_delay = 0
        self._set_rst(R, S, T)
        self._x = 0.0
        if smith is not None:
            self.smith = smith if isinstance(smith, SmithPredictor) else SmithPredictor(*smith)
        if feedforward is not None:
            self._set_ff(feedforward)
        self.last = {}

    # ------------------------------------------------------------------ coefficients
    def _set_rst(self, R, S, T):
        R = as_poly(R, "R")
        S = as_poly(S, "S")
        T = as_poly(T, "T")
        if R[0] == 0:
            raise ValueError("R has a zero leading coefficient")
        S, T, R = S / R[0], T / R[0], R / R[0]
        n = len(R)
        if n > _H - 2:
            raise ValueError("controller degree too high")
        self.R, self.S, self.T = R, S, T
        self._r = R[1:]
        self._s = _pad_to(S, n)
        self._t = _pad_to(T, n)
        self.integrating = abs(np.polyval(R, 1.0)) <= 1e-9 * max(1.0, np.max(np.abs(R)))
        if self.integrating:
            rp, rem = np.polydiv(R, [1.0, -1.0])
            self._rp = rp[1:]  # R' = z^(n-2) + ..., coefficients after the leading 1
        else:
            self._rp = None
        if self._aw_user is not None:
            aw = as_poly(self._aw_user, "aw_poly")
            aw = aw / aw[0]
            if len(aw) != n:
                raise ValueError(f"aw_poly must have degree deg R = {n - 1}")
            if np.any(np.abs(np.roots(aw)) >= 1.0):
                raise ValueError("aw_poly must be stable")
            self._aw = aw[1:]
        else:
            self._aw = np.zeros(n - 1)

    def _set_ff(self, ff):
        if hasattr(ff, "num") and hasattr(ff, "den"):
            num, den, delay = ff.num, ff.den, getattr(ff, "delay", 0)
        else:
            num, den = ff[0], ff[1]
            delay = ff[2] if len(ff) > 2 else 0
        num = as_poly(num, "feedforward numerator")
        den = as_poly(den, "feedforward denominator")
        if len(num) > len(den):
            raise ValueError("feedforward compensator must be proper")
        num, den = num / den[0], den / den[0]
        self._ff_num = np.pad(num, (len(den) - len(num), 0))
        self._ff_den = den[1:]
        self._ff_delay = int(delay)

    def _x_from_history(self):
        """Integrator state consistent with the past applied inputs: x = R' u."""
        m = len(self._rp)
        return float(self._u[0] + self._rp @ self._u[1:m + 1]) if m else float(self._u[0])

    def set_coefficients(self, R, S, T, *, smith_model=None, feedforward=None):
        """Bumpless change of R, S, T (and optionally ``smith_model=(b, a[, delay])``,
        ``feedforward``) between two samples.

        Signal histories are kept; for an integrating R the integrator state is
        re-derived from the past applied inputs, so the next output is the last one
        plus the new law's increment (no jump from the change itself).
        """
        self._set_rst(R, S, T)
        if self.integrating:
            self._x = self._x_from_history()
        if smith_model is not None:
            if self.smith is None:
                self.smith = SmithPredictor(*smith_model)
            else:
                self.smith.set_model(*smith_model)
        if feedforward is not None:
            self._set_ff(feedforward)

    def closed_loop(self, plant, h: float | None = None, *, gd=None):
        """The loop this controller closes (its R, S, T, Smith model, mismatch path and
        feedforward, the limits left out) around ``plant``, as a
        :class:`~tuken.design.report.LoopReport`: poles, margins, ``implementable`` false when
        the loop is unstable (:func:`tuken.design.report.close_loop`).

        Parameters
        ----------
        plant : control.TransferFunction, control.StateSpace or (b, a[, delay_steps])
            The "true" plant.
        h : float, optional
            Sampling period [s] (for a continuous plant or a polynomial one).
        gd : optional
            Disturbance path of the plant, for the feedforward transfer.

        Returns
        -------
        LoopReport
        """
        from .report import close_loop
        ff = None
        if self._ff_num is not None:
            ff = (self._ff_num, np.r_[1.0, self._ff_den], self._ff_delay)
        return close_loop(self.R, self.S, self.T, plant, h, smith=self.smith, mismatch_path=self.mismatch_path,
                          feedforward=ff, gd=gd)

    def mismatch_scan(self, gains=None, extra_delays=None, plant=None, h: float | None = None):
        """:func:`tuken.design.report.mismatch_scan` of this controller: the real loop over plant
        gain factors and extra delays [samples] around ``plant`` (default: the Smith model).

        Parameters
        ----------
        gains, extra_delays : array_like, optional
            Gain factors and extra delays [samples].
        plant : optional
            Nominal plant (default: the Smith model ``b/a z^-k``).
        h : float, optional
            Sampling period [s].

        Returns
        -------
        MismatchScan
        """
        from .report import mismatch_scan
        if plant is None:
            if self.smith is None:
                raise ValueError("mismatch_scan needs a plant when the controller has no Smith model")
            plant = (self.smith.b, self.smith.a, self.smith.delay)
        return mismatch_scan(self.R, self.S, self.T, plant, h if h is not None else 1.0, gains, extra_delays,
                             smith=self.smith, mismatch_path=self.mismatch_path)

    def reset(self):
        """Zero all histories and states."""
        for arr in (self._w, self._y, self._u, self._ua, self._d, self._ff):
            arr[:] = 0.0
        self._x = 0.0
        self._u_applied_prev = self.u0
        if self.smith is not None:
            self.smith.reset()

    # ----------------------------------------------------------------------- running
    def _limit(self, u):
        prev = self._u_applied_prev
        v = min(max(u, prev - self.du_max), prev + self.du_max)
        v = min(max(v, self.u_min), self.u_max)
        if self.deadband > 0 and abs(v - prev) < self.deadband:
            v = prev
        return v

    def step(self, r: float, y: float, d: float = 0.0) -> float:
        """One sample: reference ``r``, measured output ``y``, measured disturbance ``d``.

        Returns the applied (limited) control signal. ``self.last`` holds the pieces
        (``u_fb``, ``u_ff``, ``u_unlimited``, ``limited``, ``y_hat``, ``e_m``, ``frozen``,
        ``held``).

        A NaN or infinite ``y`` or ``d`` is a measurement fault: the sample is not
        used (no history, integrator or Smith-model state changes), the previous applied
        value is held and counted (``n_held``, ``consecutive_held``); after ``max_hold``
        consecutive faulty samples ValueError is raised so that the caller stops safely.
        A NaN never enters the histories, so the controller recovers at the next good
        sample.  A non-finite reference ``r`` is no measurement but the caller's error:
        ValueError at once (holding the output would hide it).
        """
        if not math.isfinite(r):
            raise ValueError(f"RSTController.step: the reference r must be finite, got {r!r}")
        if not (math.isfinite(y) and math.isfinite(d)):
            self.n_held += 1
            self.consecutive_held += 1
            if self.max_hold is not None and self.consecutive_held > self.max_hold:
                raise ValueError(f"RSTController: {self.consecutive_held} consecutive non-finite samples "
                                 f"(r={r!r}, y={y!r}, d={d!r}; limit {self.max_hold})")
            u = self._u_applied_prev
            self.last = {"u_fb": float("nan"), "u_ff": float("nan"), "u_unlimited": u, "u": u,
                         "limited": False, "y_hat": float("nan"), "e_m": float("nan"), "frozen": True,
                         "held": True}
            return u
        self.consecutive_held = 0
        if self.smith is not None:
            yh = self.smith.predict()
            em = self.smith.mismatch(y)
            if self.mismatch_path == "reference":
                w, yf = r - em, yh
            else:
                w, yf = r, yh + em
        else:
            yh, em = float("nan"), 0.0
            w, yf = r, y
        self._w = np.roll(self._w, 1)
        self._w[0] = w
        self._y = np.roll(self._y, 1)
        self._y[0] = yf
        n = len(self._t)
        v = float(self._t @ self._w[:n] - self._s @ self._y[:n])
        # feedforward
        uff = 0.0
        if self._ff_num is not None:
            self._d = np.roll(self._d, 1)
            self._d[0] = d
            m = len(self._ff_num)
            k = self._ff_delay
            cd = float(self._ff_num @ self._d[k:k + m] - self._ff_den @ self._ff[:m - 1])
            self._ff = np.roll(self._ff, 1)
            self._ff[0] = cd
            uff = -cd
        frozen = False
        if self.antiwindup == "conditional" and self.integrating:
            m = len(self._rp)
            x_new = self._x + v
            ufb = x_new - float(self._rp @ self._u[:m])
            total = self.u0 + ufb + uff
            applied = self._limit(total)
            if applied != total and v * (total - applied) > 0:
                # integrate only up to the value that puts the output on the limit
                frozen = True
                x_need = applied - self.u0 - uff + float(self._rp @ self._u[:m])
                lam = min(max((x_need - self._x) / v, 0.0), 1.0)
                x_new = self._x + lam * v
                ufb = x_new - float(self._rp @ self._u[:m])
                total_lin = total
                applied = self._limit(self.u0 + ufb + uff)
                total = total_lin
            self._x = x_new
            u_hist = applied - self.u0 - uff
        elif self.antiwindup == "none":
            ufb = v - float(self._r @ self._u[:n - 1])
            total = self.u0 + ufb + uff
            applied = self._limit(total)
            u_hist = ufb
        else:  # backcalc (also the fallback of 'conditional' for a non-integrating R)
            ufb = (v - float(self._aw @ self._u[:n - 1])
                   + float((self._aw - self._r) @ self._ua[:n - 1]))
            total = self.u0 + ufb + uff
            applied = self._limit(total)
            u_hist = ufb
        ua = applied - self.u0 - uff
        if self.antiwindup == "conditional" and self.integrating:
            u_hist = ua
        self._u = np.roll(self._u, 1)
        self._u[0] = u_hist
        self._ua = np.roll(self._ua, 1)
        self._ua[0] = ua
        if self.smith is not None:
            self.smith.update(ua if self.antiwindup != "none" else ufb)
        self._u_applied_prev = applied
        self.last = {"u_fb": ufb, "u_ff": uff, "u_unlimited": total, "u": applied,
                     "limited": applied != total, "y_hat": yh, "e_m": em, "frozen": frozen, "held": False}
        return applied


@dataclass(frozen=True)
class LoopSimulation:
    """Closed-loop simulation record (arrays of equal length, sample t = 0 ... N-1).

    Attributes
    ----------
    t : ndarray
        Times [s] (sample index times ``h``).
    r, d : ndarray
        Reference and measured disturbance.
    y : ndarray
        Plant output.
    u, u_unlimited : ndarray
        Applied and computed (before limits) control.

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> sim = simulate_loop(RSTController(d.R, d.S, d.T), d.b, d.a, 0, np.ones(30), h=0.2)
    >>> sim.t[:3], sim.u.shape
    (array([0. , 0.2, 0.4]), (30,))
    """
    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    u_unlimited: np.ndarray
    d: np.ndarray

    def plot(self):
        """Output with reference (top) and control signal (bottom); returns the Figure."""
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
        a1.step(self.t, self.r, where="post", label="reference", color="k", lw=0.8)
        a1.step(self.t, self.y, where="post", label="output")
        a2.step(self.t, self.u, where="post", label="applied u")
        a2.step(self.t, self.u_unlimited, where="post", label="computed u", ls="--")
        a1.legend()
        a2.legend()
        a2.set_xlabel("time [s]")
        return fig


def simulate_loop(controller: RSTController, b, a, delay: int, r, *, d=None, gd=None,
                  delay_d: int = 0, output_disturbance=None, h: float = 1.0,
                  y0: float = 0.0) -> LoopSimulation:
    """Run ``controller`` against the discrete plant ``y = z^-delay B/A u (+ Gd z^-delay_d d)``.

    ``r``: reference sequence; ``d``: measured disturbance sequence (fed to the
    controller's feedforward and, through ``gd=(num, den)``, to the plant);
    ``output_disturbance``: unmeasured additive output sequence. Sample ``t`` uses
    ``y(t)``, which depends on inputs up to ``t-1`` (strictly proper plant).

    Parameters
    ----------
    controller : RSTController
        The controller (its state is advanced).
    b, a : array_like
        Delay-free plant B(z)/A(z), descending powers of z.
    delay : int
        Plant delay [samples].
    r : array_like, shape (N,)
        Reference sequence.
    d : array_like, shape (N,), optional
        Measured disturbance (feedforward input; through ``gd`` into the plant).
    gd : (num, den), optional
        Disturbance path Gd(z).
    delay_d : int
        Delay of the disturbance path [samples].
    output_disturbance : array_like, shape (N,), optional
        Unmeasured additive output disturbance.
    h : float
        Sampling period [s] (only for the time axis).
    y0 : float
        Output offset.

    Returns
    -------
    LoopSimulation

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> sim = simulate_loop(RSTController(d.R, d.S, d.T), d.b, d.a, 0, np.zeros(60), h=0.2,
    ...                     output_disturbance=np.ones(60))
    >>> round(float(sim.y[-1]), 4)                                   # integrator rejects the step
    0.0
    """
    b = as_poly(b, "b")
    a = as_poly(a, "a")
    b, a = b / a[0], a / a[0]
    r = np.asarray(r, float)
    N = len(r)
    d = np.zeros(N) if d is None else np.asarray(d, float)
    od = np.zeros(N) if output_disturbance is None else np.asarray(output_disturbance, float)
    na = len(a) - 1
    bb = np.pad(b, (na + 1 - len(b), 0))
    yp = np.zeros(N)
    u = np.zeros(N)
    uu = np.zeros(N)
    if gd is not None:
        gdn = as_poly(gd[0])
        gdd = as_poly(gd[1])
        gdn, gdd = gdn / gdd[0], gdd / gdd[0]
        dshift = np.r_[np.zeros(delay_d), d[:N - delay_d]] if delay_d else d
        ygd = signal.lfilter(np.pad(gdn, (len(gdd) - len(gdn), 0)), gdd, dshift)
    else:
        ygd = np.zeros(N)
    for t in range(N):
        acc = 0.0
        for i in range(1, na + 1):
            if t - i >= 0:
                acc -= a[i] * yp[t - i]
            ti = t - i - delay
            if ti >= 0:
                acc += bb[i] * u[ti]
        yp[t] = acc
        y = y0 + yp[t] + ygd[t] + od[t]
        u[t] = controller.step(r[t], y, d[t]) - controller.u0
        uu[t] = controller.last["u_unlimited"] - controller.u0
    yv = y0 + yp + ygd + od
    return LoopSimulation(t=np.arange(N) * h, r=r, y=yv, u=u + controller.u0,
                          u_unlimited=uu + controller.u0, d=d)
