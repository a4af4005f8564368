"""Design reports: closed loop, sensitivity functions, margins and step responses.

A :class:`DesignReport` is attached to every RST design. The cheap facts that decide
whether the design can be used (implementability, reasons, closed-loop and controller
poles, the closed-loop identity residual) are computed eagerly; the frequency-domain
quantities and simulated step responses are computed on first access (so that the
0.2 s adaptive loop does not pay for them).

Notation (descending powers of z, Section 5.2 of Tuken 1991): plant ``B/A``
(delay-free), controller ``R u = T r - S y``, characteristic polynomial
``Ac = A R + B S``. Sensitivity functions of the delay-free loop (the loop that the
Smith predictor presents to the controller, Fig. 5.4):

* output sensitivity      ``S_o = A R / Ac``   (``1/(1+L)``, ``L = B S/(A R)``)
* complementary           ``T_o = B S / Ac``
* control sensitivity     ``S_u = A S / Ac``   (from output disturbance to u)
* reference to output     ``G_yr = B T / Ac``  (= ``Bm/Am`` when the design is right)
* reference to control    ``G_ur = A T / Ac``
"""
from __future__ import annotations

import html
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import signal

from tuken.poly import polyadd, polymul

__all__ = ["DesignReport", "StepResponse", "closed_loop_step"]


@dataclass(frozen=True)
class StepResponse:
    """Simulated unit-step responses of the nominal closed loop.

    ``t`` [s]; ``y``/``u`` for a unit reference step; ``y_dist``/``u_dist`` for a unit
    step output (load) disturbance added to the measured output.

    Attributes
    ----------
    t : ndarray
        Times [s].
    y, u : ndarray
        Output and control for a unit reference step.
    y_dist, u_dist : ndarray
        Output and control for a unit output-disturbance step.

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> st = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25).report.step
    >>> round(float(st.y[-1]), 4), round(float(st.y_dist[-1]), 4)
    (1.0, 0.0)
    """
    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    y_dist: np.ndarray
    u_dist: np.ndarray


def _filt(num, den, x):
    """``y = num/den x`` with num, den in descending powers of z, same-degree aligned.

    ``den`` must have degree >= ``num`` (causal). Both are padded to the same length so
    that the leading coefficient corresponds to the same power of z.
    """
    num = np.asarray(num, float)
    den = np.asarray(den, float)
    n = max(len(num), len(den))
    num = np.pad(num, (n - len(num), 0))
    den = np.pad(den, (n - len(den), 0))
    return signal.lfilter(num, den, x)


def closed_loop_step(b, a, R, S, T, n: int = 26):
    """Reference step and output-disturbance step responses of ``R u = T r - S y``.

    Returns ``(y, u, y_dist, u_dist)`` of length ``n`` (sample 0 is the step instant).

    Parameters
    ----------
    b, a : array_like
        Plant B(z)/A(z), descending powers of z (delay folded into A).
    R, S, T : array_like
        The controller.
    n : int
        Number of samples.

    Returns
    -------
    y, u : ndarray, shape (n,)
        Output and control for a unit reference step.
    y_dist, u_dist : ndarray, shape (n,)
        The same for a unit output-disturbance step.

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> y, u, yd, ud = closed_loop_step(d.b, d.a, d.R, d.S, d.T, 40)
    >>> float(np.round(y[-1], 6)), float(np.round(yd[-1], 6))   # tracks; rejects the step
    (1.0, 0.0)
    """
    ac = polyadd(polymul(a, R), polymul(b, S))
    step = np.ones(n)
    y = _filt(polymul(b, T), ac, step)
    u = _filt(polymul(a, T), ac, step)
    # output disturbance v: y = v + B/A u, u = -S/R y  ->  y = A R/Ac v, u = -A S/Ac v
    y_d = _filt(polymul(a, R), ac, step)
    u_d = -_filt(polymul(a, S), ac, step)
    return y, u, y_d, u_d


@dataclass(frozen=True, eq=False)
class DesignReport:
    """Everything needed to judge an RST design (issue 4, item 4).

    Attributes
    ----------
    R, S, T, a_o, b, a, h : the design and its plant (descending powers, ``h`` in s).
    Bm, Am : the desired model the design should realise.
    implementable : bool -- False when the controller is unstable (a root of R other
        than the integrator's ``z = 1`` on or outside the unit circle), non-causal
        (deg S or deg T > deg R), the closed loop is unstable, the Diophantine
        equation had no solution, or a requested ``max_control`` was not met.
    reasons : tuple of str -- why it is not implementable (empty when it is).
    closed_loop_poles : roots of ``A R + B S``.
    controller_poles : roots of ``R``.
    identity_error : max coefficient of ``B T Am - Bm (A R + B S)`` relative to the
        largest coefficient involved; ~1e-15 when ``B T/(A R + B S) = Bm/Am`` holds.
    diophantine_residual, diophantine_cond : from the Sylvester solve.

    Lazy properties (computed on first use):
    frequency, sensitivity (dict of |S_o|, |T_o|, |S_u| on the grid), Ms, Mt, Mu,
    modulus_margin (= 1/Ms), delay_margin (s), delay_margin_samples, step (StepResponse),
    peak_control (max |u| for a unit reference step).

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> rep = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25).report
    >>> rep.implementable, bool(rep.identity_error < 1e-10), bool(rep.modulus_margin > 0.3)
    (True, True, True)
    """
    b: np.ndarray
    a: np.ndarray
    R: np.ndarray
    S: np.ndarray
    T: np.ndarray
    Am: np.ndarray
    Bm: np.ndarray
    a_o: float
    h: float
    implementable: bool
    reasons: tuple
    closed_loop_poles: np.ndarray
    controller_poles: np.ndarray
    identity_error: float
    diophantine_residual: float = float("nan")
    diophantine_cond: float = float("nan")
    n_step: int = 26
    title: str = "RST design"
    notes: tuple = field(default=())

    # ---------------------------------------------------------------- frequency domain
    @cached_property
    def frequency(self) -> np.ndarray:
        """Frequency grid [rad/s], 0 < w <= pi/h (Nyquist), log-spaced."""
        wn = np.pi / self.h
        return np.geomspace(wn * 1e-3, wn, 600)

    def _valid(self) -> bool:
        return bool(np.all(np.isfinite(self.R)) and np.all(np.isfinite(self.S)))

    @cached_property
    def sensitivity(self) -> dict:
        """``{'So': |A R/Ac|, 'To': |B S/Ac|, 'Su': |A S/Ac|}`` on :attr:`frequency`."""
        if not self._valid():
            nan = np.full(self.frequency.shape, np.nan)
            return {"So": nan, "To": nan, "Su": nan}
        z = np.exp(1j * self.frequency * self.h)
        A = np.polyval(self.a, z)
        B = np.polyval(self.b, z)
        R = np.polyval(self.R, z)
        S = np.polyval(self.S, z)
        ac = A * R + B * S
        return {"So": np.abs(A * R / ac), "To": np.abs(B * S / ac), "Su": np.abs(A * S / ac)}

    @property
    def Ms(self) -> float:
        """Peak of the output sensitivity |S_o| (>= 1 for any loop)."""
        return float(np.max(self.sensitivity["So"]))

    @property
    def Mt(self) -> float:
        """Peak of the complementary sensitivity |T_o|."""
        return float(np.max(self.sensitivity["To"]))

    @property
    def Mu(self) -> float:
        """Peak of the control sensitivity |S_u| (noise/disturbance to actuator gain)."""
        return float(np.max(self.sensitivity["Su"]))

    @property
    def modulus_margin(self) -> float:
        """``1/Ms``: the smallest distance of the Nyquist curve of L from -1."""
        return 1.0 / self.Ms

    @cached_property
    def delay_margin(self) -> float:
        """Extra loop delay [s] that destabilises the delay-free loop ``L = B S/(A R)``.

        ``min(phase_margin(w_c)/w_c)`` over the gain crossovers; ``inf`` if |L| never
        crosses 1; 0 if the nominal closed loop is unstable. This is the loop that the
        Smith predictor presents to the controller, so it measures how much unmodelled
        delay the design tolerates.
        """
        if not self._valid() or np.any(np.abs(self.closed_loop_poles) >= 1.0):
            return 0.0
        w = np.linspace(1e-4, np.pi / self.h, 4000)
        z = np.exp(1j * w * self.h)
        L = np.polyval(self.b, z) * np.polyval(self.S, z) / (
            np.polyval(self.a, z) * np.polyval(self.R, z))
        mag = np.abs(L) - 1.0
        idx = np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))
        if idx.size == 0:
            return float("inf")
        dms = []
        for i in idx:
            f = mag[i] / (mag[i] - mag[i + 1])
            wc = w[i] + f * (w[i + 1] - w[i])
            Lc = L[i] + f * (L[i + 1] - L[i])
            pm = np.mod(np.angle(Lc) + np.pi, 2 * np.pi)
            dms.append(pm / wc)
        return float(min(dms))

    @cached_property
    def margins(self) -> dict:
        """Classical margins of ``L = B S/(A R)`` by ``control.stability_margins``:
        ``gain_margin`` (factor), ``phase_margin`` (deg), ``stability_margin`` (min |1 + L|,
        = :attr:`modulus_margin` up to the grid), crossover frequencies [rad/s]."""
        import control
        nan = float("nan")
        keys = ("gain_margin", "phase_margin", "stability_margin", "w_phase_crossover",
                "w_gain_crossover", "w_stability_margin")
        if not self._valid():
            return dict.fromkeys(keys, nan)
        L = control.tf(polymul(self.b, self.S), polymul(self.a, self.R), self.h)
        with np.errstate(all="ignore"):
            vals = control.stability_margins(L)
        return {k: float(v) for k, v in zip(keys, vals)}

    @property
    def delay_margin_samples(self) -> float:
        """:attr:`delay_margin` in sampling periods."""
        return self.delay_margin / self.h

    # ----------------------------------------------------------------------- time domain
    @cached_property
    def step(self) -> StepResponse:
        """Unit reference step and unit output-disturbance step (``n_step`` samples)."""
        n = self.n_step
        t = np.arange(n) * self.h
        if not self._valid():
            nan = np.full(n, np.nan)
            return StepResponse(t, nan, nan, nan, nan)
        y, u, yd, ud = closed_loop_step(self.b, self.a, self.R, self.S, self.T, n)
        return StepResponse(t, y, u, yd, ud)

    @property
    def peak_control(self) -> float:
        """max |u| for a unit reference step (Section 5.3 step 7)."""
        return float(np.max(np.abs(self.step.u)))

    # -------------------------------------------------------------------------- display
    def summary(self) -> dict:
        """Plain dict of the headline numbers (for tables and logging)."""
        return {
            "implementable": self.implementable,
            "reasons": list(self.reasons),
            "R": self.R.tolist(), "S": self.S.tolist(), "T": self.T.tolist(),
            "a_o": self.a_o,
            "closed_loop_poles": self.closed_loop_poles.tolist(),
            "controller_poles": self.controller_poles.tolist(),
            "identity_error": self.identity_error,
            "Ms": self.Ms, "Mt": self.Mt, "Mu": self.Mu,
            "modulus_margin": self.modulus_margin,
            "delay_margin_s": self.delay_margin,
            "peak_control": self.peak_control,
        }

    def plot(self, fig=None, label: str | None = None):
        """Step response of output (top) and control signal (bottom), as Figs 5.3/6.3/6.4.

        Returns the matplotlib Figure (never calls ``plt.show()``). Pass ``fig`` to
        overlay several designs.
        """
        import matplotlib.pyplot as plt
        if fig is None:
            fig, _ = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
        ax_y, ax_u = fig.axes[:2]
        st = self.step
        lab = label or self.title
        ax_y.step(st.t, st.y, where="post", label=lab)
        ax_u.step(st.t, st.u, where="post", label=lab)
        ax_y.set_ylabel("output (torque), unit step")
        ax_u.set_ylabel("control signal u")
        ax_u.set_xlabel("time [s]")
        ax_y.grid(True, alpha=0.3)
        ax_u.grid(True, alpha=0.3)
        ax_y.legend(loc="best", fontsize="small")
        return fig

    def _repr_html_(self) -> str:
        def p(x):
            return "[" + ", ".join(f"{v:.4g}" for v in np.atleast_1d(x)) + "]"

        def c(x):
            return ", ".join(f"{complex(v):.4g}" for v in np.atleast_1d(x))
        status = ("<span style='color:green'>implementable</span>" if self.implementable
                  else "<span style='color:red'>NOT implementable: "
                  + html.escape("; ".join(self.reasons)) + "</span>")
        rows = [
            ("status", status), ("R", p(self.R)), ("S", p(self.S)), ("T", p(self.T)),
            ("a_o", f"{self.a_o:.4g}"), ("Am", p(self.Am)), ("Bm", p(self.Bm)),
            ("closed-loop poles", c(self.closed_loop_poles)),
            ("controller poles", c(self.controller_poles)),
            ("identity error", f"{self.identity_error:.2e}"),
        ]
        if self._valid():
            rows += [("Ms / modulus margin", f"{self.Ms:.3f} / {self.modulus_margin:.3f}"),
                     ("Mt, Mu", f"{self.Mt:.3f}, {self.Mu:.3f}"),
                     ("delay margin", f"{self.delay_margin:.3f} s "
                      f"({self.delay_margin_samples:.2f} samples)"),
                     ("peak |u| (unit step)", f"{self.peak_control:.4g}")]
        body = "".join(f"<tr><th style='text-align:left'>{k}</th><td>{v}</td></tr>"
                       for k, v in rows)
        return f"<table><caption>{html.escape(self.title)}</caption>{body}</table>"
