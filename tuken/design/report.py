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

__all__ = ["DesignReport", "StepResponse", "closed_loop_step", "first_destabilising_delay"]


def _search_limit(estimate_samples):
    est = estimate_samples if np.isfinite(estimate_samples) else 0.0
    return int(min(max(200, np.ceil(4 * est) + 10), 2000))


def first_destabilising_delay(b, a, R, S, k_max: int = 200) -> float:
    """Smallest k in 1..``k_max`` for which ``A R z^k + B S`` (an extra delay of k samples in the
    loop ``B S/(A R)``) has a root with ``|z| >= 1``; ``inf`` if none does.

    Parameters
    ----------
    b, a, R, S : array_like
        Plant and controller, descending powers of z.
    k_max : int
        Largest extra delay tried [samples].

    Returns
    -------
    float

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> first_destabilising_delay(d.b, d.a, d.R, d.S)     # one extra sample: unstable
    1.0
    """
    ar = polymul(a, R)
    bs = polymul(b, S)
    # |L| < 1 at every frequency (and at z = 1, -1): no delay destabilises the loop
    w = np.linspace(0.0, np.pi, 4097)
    z = np.exp(1j * w)
    if np.all(np.abs(np.polyval(bs, z)) < np.abs(np.polyval(ar, z))):
        return float("inf")
    for k in range(1, int(k_max) + 1):
        p = polyadd(np.concatenate([ar, np.zeros(k)]), bs)
        if np.max(np.abs(np.roots(p))) >= 1.0 - 1e-12:
            return float(k)
    return float("inf")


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
    modulus_margin (= 1/Ms), delay_margin (s, exact in discrete time), delay_margin_samples,
    destabilising_delay_samples, delay_margin_continuous (the crossover estimate), step (StepResponse),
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

    def _loop_response(self, w):
        z = np.exp(1j * w * self.h)
        return np.polyval(self.b, z) * np.polyval(self.S, z) / (np.polyval(self.a, z) * np.polyval(self.R, z))

    @cached_property
    def delay_margin_continuous(self) -> float:
        """``min(phase_margin(w_c)/w_c)`` over the gain crossovers of ``L = B S/(A R)`` [s]:
        the delay margin of a continuous loop.  In discrete time it is only an estimate (it
        misses the point z = -1, where one extra sample turns ``L(-1)`` into ``-L(-1)``);
        :attr:`delay_margin` is the exact one.  ``inf`` if |L| never crosses 1; 0 if the
        nominal closed loop is unstable."""
        if not self._valid() or np.any(np.abs(self.closed_loop_poles) >= 1.0):
            return 0.0
        w = np.linspace(1e-4, np.pi / self.h, 4000)
        L = self._loop_response(w)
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
    def destabilising_delay_samples(self) -> float:
        """The smallest whole number k >= 1 of extra loop delay samples for which
        ``A R z^k + B S`` has a root on or outside the unit circle (a direct search over k);
        0 if the nominal loop is unstable; ``inf`` if no extra delay destabilises the loop
        (|L| < 1 at every frequency, or no k up to ``max(200, 4 x`` the continuous estimate)
        does)."""
        if not self._valid() or np.any(np.abs(self.closed_loop_poles) >= 1.0):
            return 0.0
        return first_destabilising_delay(self.b, self.a, self.R, self.S,
                                         _search_limit(self.delay_margin_continuous / self.h))

    @cached_property
    def delay_margin(self) -> float:
        """Extra loop delay [s] the loop ``L = B S/(A R)`` tolerates, in discrete time: whole
        samples only, ``(destabilising_delay_samples - 1) h`` (every extra delay of 0 .. that
        many samples keeps the loop stable, one more sample destabilises it).  ``inf`` if no
        delay destabilises the loop; 0 if the nominal loop is unstable.  This is the loop the
        Smith predictor presents to the controller, so it measures how much unmodelled delay
        the design tolerates (:meth:`tuken.design.RSTController.closed_loop` closes the real
        loop against a given plant)."""
        k = self.destabilising_delay_samples
        if k == 0:
            return 0.0
        return float("inf") if not np.isfinite(k) else (k - 1) * self.h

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
            "destabilising_delay_samples": self.destabilising_delay_samples,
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


# ----------------------------------------------------------------------------- the real loop
def _true_plant(plant, h):
    """``(B, A z^d, h)`` of a plant given as a python-control TransferFunction (discrete, or
    continuous with ``delay_s`` sampled at ``h``) or as ``(b, a[, delay_steps])``."""
    import control

    from tuken.design._discrete import plant_polynomials
    from tuken.poly import as_poly
    if isinstance(plant, (control.TransferFunction, control.StateSpace)):
        if isinstance(plant, control.StateSpace):
            g = control.ss2tf(plant)
            if hasattr(plant, "delay_s"):
                g.delay_s = plant.delay_s
            plant = g
        b, a, hh, d = plant_polynomials(plant, h)
    else:
        if not 2 <= len(plant) <= 3:
            raise ValueError("plant must be a TransferFunction or (b, a[, delay_steps])")
        b, a = as_poly(plant[0], "plant b"), as_poly(plant[1], "plant a")
        d = int(plant[2]) if len(plant) == 3 else 0
        if d < 0:
            raise ValueError(f"plant delay_steps must be >= 0, got {d}")
        hh = h
        b, a = b / a[0], a / a[0]
    if hh is None or not (np.isfinite(hh) and hh > 0):
        raise ValueError(f"the sampling period h must be a positive number of seconds, got {hh!r}")
    return np.asarray(b, float), np.concatenate([np.asarray(a, float), np.zeros(int(d))]), float(hh)


def loop_polynomials(R, S, T, smith=None, mismatch_path: str = "reference"):
    """The controller of the real loop as one linear block ``u = (N_r r - N_y y) / D``.

    With a Smith model ``(b0, a0, k)`` driven by the feedback part of u
    (:class:`~tuken.design.RSTController`), ``y_hat = b0/a0 u`` and ``e_m = y - z^-k y_hat``:

    * ``"feedback"`` (Fig. 5.4, ``R u = T r - S (y_hat + e_m)``):
      ``D = a0 z^k R + S b0 (z^k - 1)``, ``N_y = a0 z^k S``;
    * ``"reference"`` (the listing, ``R u = T (r - e_m) - S y_hat``):
      ``D = a0 z^k R + (S z^k - T) b0``, ``N_y = a0 z^k T``;

    and ``N_r = a0 z^k T`` in both; without a Smith model ``D = R``, ``N_y = S``, ``N_r = T``.

    Parameters
    ----------
    R, S, T : array_like
        The controller, descending powers of z.
    smith : (b0, a0, k) or SmithPredictor or None
        The controller's delay-free model and its delay [samples].
    mismatch_path : "reference" or "feedback"

    Returns
    -------
    D, N_y, N_r : ndarray
    """
    R, S, T = (np.asarray(p, float) for p in (R, S, T))
    if smith is None:
        return R, S, T
    if hasattr(smith, "b") and hasattr(smith, "a"):
        b0, a0, k = smith.b, smith.a, smith.delay
    else:
        b0, a0, k = smith
    b0, a0, k = np.asarray(b0, float), np.asarray(a0, float), int(k)
    a0z = np.concatenate([a0, np.zeros(k)])
    zk = np.r_[1.0, np.zeros(k)]
    if mismatch_path == "feedback":
        D = polyadd(polymul(a0z, R), polymul(polymul(S, b0), polyadd(zk, [-1.0])))
        Ny = polymul(a0z, S)
    elif mismatch_path == "reference":
        D = polyadd(polymul(a0z, R), polymul(polyadd(polymul(S, zk), -T), b0))
        Ny = polymul(a0z, T)
    else:
        raise ValueError(f"mismatch_path must be 'reference' or 'feedback', got {mismatch_path!r}")
    return D, Ny, polymul(a0z, T)


@dataclass(frozen=True, eq=False)
class LoopReport:
    """The closed loop of a controller (RST, Smith model, feedforward) against a given plant.

    Attributes
    ----------
    b, a : ndarray
        The plant ``B/A`` (its delay as ``z^d`` in A), descending powers of z.
    D, N_y, N_r : ndarray
        The controller as one block, ``D u = N_r r - N_y y`` (:func:`loop_polynomials`).
    h : float
        Sampling period [s].
    poles : ndarray
        Closed-loop poles, the roots of ``A D + B N_y`` (hidden modes of the Smith model
        included: they are poles of the implementation).
    implementable : bool
        All poles strictly inside the unit circle (and the nominal design implementable,
        when it was given).
    reasons : tuple of str
    feedforward_tf : control.TransferFunction or None
        Measured disturbance to output, when a disturbance path was given.

    Examples
    --------
    >>> from tuken.design import pole_placement
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> lp = d.closed_loop(([0.081 * 1.3, 0.064 * 1.3], [1, -1.389, 0.502]))
    >>> lp.implementable, bool(lp.spectral_radius < 1)
    (True, True)
    """

    b: np.ndarray
    a: np.ndarray
    D: np.ndarray
    N_y: np.ndarray
    N_r: np.ndarray
    h: float
    poles: np.ndarray
    implementable: bool
    reasons: tuple = ()
    feedforward_tf: object = None

    @property
    def spectral_radius(self) -> float:
        """Largest closed-loop pole modulus (>= 1: unstable)."""
        return float(np.max(np.abs(self.poles))) if self.poles.size else 0.0

    @property
    def stable(self) -> bool:
        return bool(self.spectral_radius < 1.0)

    @property
    def loop_tf(self):
        """Loop gain ``L = B N_y/(A D)`` (break at the plant input) as ``control.TransferFunction``."""
        import control
        return control.tf(polymul(self.b, self.N_y), polymul(self.a, self.D), self.h)

    @property
    def closed_loop_tf(self):
        """Reference to output ``B N_r / (A D + B N_y)``."""
        import control
        return control.tf(polymul(self.b, self.N_r), polyadd(polymul(self.a, self.D), polymul(self.b, self.N_y)),
                          self.h)

    @cached_property
    def margins(self) -> dict:
        """``gain_margin``, ``phase_margin`` (deg), ``stability_margin`` and crossover
        frequencies of :attr:`loop_tf` by ``control.stability_margins``."""
        import control
        keys = ("gain_margin", "phase_margin", "stability_margin", "w_phase_crossover",
                "w_gain_crossover", "w_stability_margin")
        with np.errstate(all="ignore"):
            vals = control.stability_margins(self.loop_tf)
        return {k: float(v) for k, v in zip(keys, vals)}

    @cached_property
    def destabilising_delay_samples(self) -> float:
        """Smallest extra delay [samples] that destabilises this loop (0 if it is unstable)."""
        if not self.stable:
            return 0.0
        return first_destabilising_delay(self.b, self.a, self.D, self.N_y)

    @property
    def delay_margin(self) -> float:
        """Extra delay [s] this loop tolerates (whole samples, as :attr:`DesignReport.delay_margin`)."""
        k = self.destabilising_delay_samples
        return 0.0 if k == 0 else (float("inf") if not np.isfinite(k) else (k - 1) * self.h)

    def summary(self) -> dict:
        m = self.margins
        return {"implementable": self.implementable, "reasons": list(self.reasons),
                "spectral_radius": self.spectral_radius, "gain_margin": m["gain_margin"],
                "phase_margin_deg": m["phase_margin"], "delay_margin_s": self.delay_margin}

    def __repr__(self) -> str:
        m = self.margins
        state = "implementable" if self.implementable else "NOT implementable: " + "; ".join(self.reasons)
        return (f"LoopReport({state}; max |pole| {self.spectral_radius:.4g}, gain margin {m['gain_margin']:.3g}, "
                f"phase margin {m['phase_margin']:.3g} deg)")


def close_loop(R, S, T, plant, h=None, *, smith=None, mismatch_path: str = "reference", feedforward=None,
               gd=None, nominal=None) -> LoopReport:
    """Close the real loop of the controller ``(R, S, T)`` (with its Smith model and
    feedforward) around ``plant``: the loop that :func:`~tuken.design.simulate_loop` runs.

    Parameters
    ----------
    R, S, T : array_like
        The controller.
    plant : control.TransferFunction, control.StateSpace or (b, a[, delay_steps])
        The "true" plant (continuous: sampled by the ZOH at ``h``, its ``delay_s`` kept).
    h : float, optional
        Sampling period [s] (needed unless the plant is discrete with its ``dt``).
    smith : (b0, a0, k), SmithPredictor or None
        The controller's delay-free model and model delay [samples].
    mismatch_path : "reference" or "feedback"
        Where the Smith mismatch enters (:mod:`tuken.design.controller`).
    feedforward : (num, den[, delay]) or FeedforwardDesign, optional
        ``Cd(z)``, ``u_ff = -Cd z^-delay d``.
    gd : (num, den[, delay_steps]), optional
        Disturbance path of the plant (for :attr:`LoopReport.feedforward_tf`).
    nominal : DesignReport, optional
        The nominal design: its reasons are kept.

    Returns
    -------
    LoopReport
    """
    import control
    b, a, h = _true_plant(plant, h)
    D, Ny, Nr = loop_polynomials(R, S, T, smith, mismatch_path)
    char = polyadd(polymul(a, D), polymul(b, Ny))
    poles = np.roots(char) if len(char) > 1 else np.zeros(0, complex)
    reasons = list(nominal.reasons) if nominal is not None else []
    if poles.size and np.max(np.abs(poles)) >= 1.0:
        p = poles[np.argmax(np.abs(poles))]
        reasons.append(f"the loop around the given plant is unstable (pole at {complex(p):.4g}, |z| = {abs(p):.4g})")
    ff_tf = None
    if feedforward is not None and gd is not None:
        if hasattr(feedforward, "num"):
            fn, fd, fk = feedforward.num, feedforward.den, getattr(feedforward, "delay", 0)
        else:
            fn, fd = feedforward[0], feedforward[1]
            fk = feedforward[2] if len(feedforward) > 2 else 0
        gb, ga, _ = _true_plant(gd, h)
        z = control.tf([1.0, 0.0], [1.0], h)
        sens = control.tf(polymul(a, D), char, h)
        Gp = control.tf(b, a, h)
        Cd = control.tf(fn, fd, h) * (z ** -int(fk) if fk else 1)
        ff_tf = sens * (control.tf(gb, ga, h) - Gp * Cd)
    return LoopReport(b, a, D, Ny, Nr, h, poles, not reasons, tuple(reasons), ff_tf)


@dataclass(frozen=True, eq=False)
class MismatchScan:
    """Stability of the real loop over a grid of plant gain factors and extra delays.

    Attributes
    ----------
    gains : ndarray
        Factors on the plant gain.
    extra_delays : ndarray
        Extra plant delay [samples] (integers, may be negative down to -model delay).
    spectral_radius : ndarray, shape (len(gains), len(extra_delays))
        Largest closed-loop pole modulus.
    gain_margin, phase_margin : ndarray
        Of each loop (deg).
    h : float
    """

    gains: np.ndarray
    extra_delays: np.ndarray
    spectral_radius: np.ndarray
    gain_margin: np.ndarray
    phase_margin: np.ndarray
    h: float

    @property
    def stable(self) -> np.ndarray:
        return self.spectral_radius < 1.0

    def plot(self, ax=None):
        """Map of the largest closed-loop pole modulus, the stability boundary drawn.  Returns the Figure."""
        import matplotlib.pyplot as plt
        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4))
        else:
            fig = ax.figure
        X, Y = np.meshgrid(self.extra_delays, self.gains)
        m = ax.pcolormesh(X, Y, np.minimum(self.spectral_radius, 1.5), shading="nearest", cmap="RdYlGn_r",
                          vmin=0.5, vmax=1.5)
        if np.any(self.stable) and np.any(~self.stable):
            ax.contour(X, Y, self.spectral_radius, levels=[1.0], colors="k")
        fig.colorbar(m, ax=ax, label="max |closed-loop pole|")
        ax.set_xlabel("extra plant delay (samples)")
        ax.set_ylabel("plant gain factor")
        ax.set_title("real loop under model mismatch (black: stability boundary)")
        return fig


def mismatch_scan(R, S, T, plant, h=None, gains=None, extra_delays=None, *, smith=None,
                  mismatch_path: str = "reference") -> MismatchScan:
    """:func:`close_loop` around ``gain x plant x z^-extra`` for every gain and extra delay.

    Parameters
    ----------
    R, S, T, plant, h, smith, mismatch_path
        As :func:`close_loop` (``plant``: the nominal plant the mismatch is applied to).
    gains : array_like, optional
        Gain factors (default 0.5 .. 2, 16 values).
    extra_delays : array_like of int, optional
        Extra delays [samples] (default -1 .. 4, limited below by the plant's own delay).

    Returns
    -------
    MismatchScan
    """
    b, a, h = _true_plant(plant, h)
    d0 = len(a) - len(np.trim_zeros(a, "b"))
    gains = np.linspace(0.5, 2.0, 16) if gains is None else np.asarray(gains, float)
    ks = np.arange(-1, 5) if extra_delays is None else np.asarray(extra_delays, int)
    ks = ks[ks >= -d0]
    a_free = np.trim_zeros(a, "b") if d0 else a
    rad = np.empty((gains.size, ks.size))
    gm, pm = np.empty_like(rad), np.empty_like(rad)
    for i, g in enumerate(gains):
        for j, k in enumerate(ks):
            lp = close_loop(R, S, T, (g * b, a_free, d0 + int(k)), h, smith=smith, mismatch_path=mismatch_path)
            rad[i, j] = lp.spectral_radius
            mg = lp.margins
            gm[i, j], pm[i, j] = mg["gain_margin"], mg["phase_margin"]
    return MismatchScan(gains, ks, rad, gm, pm, h)
