"""RST pole-zero placement (Section 5.2) and the modified observer search (Section 5.3).

Plant (delay-free, z domain, descending powers): ``B(z)/A(z)``, ``A`` monic of degree
n, ``deg B < n``. Controller: ``R(z) u = T(z) r - S(z) y``.

Algorithm (Tuken 1991, Sections 5.2/5.3, after Astrom & Wittenmark):

1. Desired model ``Am = (z - a)^n``, ``a = exp(-h/tau)`` (Eqs 5.15-5.19), or any
   monic ``Am`` of degree n passed as ``am``.
2. ``B = B+ B-``: with ``cancel_zeros=True`` ``B+ = B/b_lead`` (monic) and
   ``B- = b_lead`` (Section 5.3.1 step 2); with ``False`` ``B+ = 1``, ``B- = B``;
   with ``"stable"`` only the zeros strictly inside the unit circle go to ``B+``.
3. ``Bm = B- Bm*`` with ``Bm* = Am(1)/B-(1) z^deg B+`` so the static gain is one
   (Eqs 5.15-5.19; for ``"stable"`` this is the natural generalisation).
4. Integrator: ``R = (z - 1) R1 B+`` (Eqs 5.6, 5.20).
5. Observer ``Ao = (z - a_o)^l``; ``l = 2n - deg Am - deg B+`` with an integrator
   (Eq 5.21), and one less without (Astrom & Wittenmark's minimal degree, which is
   what the listing's ``control1``, ``control2``, ``control2c`` use; Eq 5.21 would give
   a non-minimal controller there -- see ``book/findings/findings_design.md``).
6. Solve ``A (z-1) R1 + B- S = Ao Am`` (Eq 5.8; without integrator drop ``(z-1)``)
   with ``deg S = deg A`` (``deg A - 1`` without integrator).
7. ``R = B+ (z-1) R1`` (Eq 5.9), ``T = Bm* Ao`` (Eq 5.10).

Modified algorithm (Section 5.3, steps 1-8): start with ``a_o = 0`` and increase it by
``observer_step`` (0.01) until every root of ``R1`` is strictly inside the unit circle
(the roots of ``R1``, not the integrator root ``z = 1``, which round-off puts at
``1 +- eps``; the listing's ``control3i`` tests all roots of R with ``roots`` -- see the
findings) and, if ``max_control`` is given, until the peak |u| of the simulated
output-disturbance step is at most ``max_control`` (step 7). The whole search path is
returned.

Finding (step 7): for a reference step the nominal control signal is
``u/r = A T/(A R + B S) = A Bm*/(B+ Am)`` -- the observer cancels -- so the peak |u| of a
*reference* step cannot be changed by ``a_o``; step 7 only has an effect on the
response to disturbances (or to model mismatch). We therefore test the
output-disturbance step and report the reference-step peak separately.

The Sylvester matrix of ``A(z-1)`` and ``B-`` does not depend on ``a_o``, so it is
factorised once per design and each search step costs one small matrix-vector product
and one root computation (a second-order plant designs in well under 1 ms).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tuken.design._discrete import plant_polynomials  # noqa: F401  (re-exported)
from tuken.design.desired import DesiredModel, desired_model, second_order_poles  # noqa: F401  (re-exported)
from tuken.design.report import DesignReport, closed_loop_step
from tuken.poly import as_poly, common_roots, polyadd, polymul, polypow, roots, sylvester, trim

__all__ = ["DesiredModel", "SearchStep", "PolePlacementDesign", "desired_model",
           "pole_placement", "second_order_poles", "plant_polynomials", "OBSERVER_STEP",
           "MAX_PLANT_DEGREE", "MAX_SCALE_RATIO"]

OBSERVER_STEP = 0.01
"""Delta a_o of Section 5.3.1 step 7 (and ``del=0.01`` in ``control3i``)."""

MAX_PLANT_DEGREE = 100
"""Largest deg A accepted.  A delay of d samples folded into A (``A z^d``) raises the degree
by d; the design cost grows with the cube of the degree (root computation at every observer
step), about 1.6 s at degree 100.  Longer delays: design the delay-free plant and run it with
a :class:`~tuken.design.SmithPredictor` (Section 5.4)."""

MAX_SCALE_RATIO = 1e12
"""|b|/|a| (largest coefficients) outside [1/MAX_SCALE_RATIO, MAX_SCALE_RATIO] is refused:
the Diophantine solution then scales like a/b (S, T of order 1e300 for b = 1e-300) and the
design is numerically meaningless; rescale the plant's units first."""


@dataclass(frozen=True)
class SearchStep:
    """One step of the modified observer search (Section 5.3, steps 3-7).

    ``r1_roots``: roots of R1 for this ``a_o``; ``max_root``: their largest modulus
    (0 when R1 is constant); ``peak_u``: max |u| of the simulated output-disturbance
    step (only computed when ``max_control`` was given, else NaN); ``accepted``: the
    step ended the search.

    Attributes
    ----------
    a_o : float
        The observer pole tried.
    r1_roots : ndarray
        Roots of R1.
    max_root : float
        Their largest modulus.
    peak_u : float
        Peak |u| of the disturbance step (NaN unless ``max_control``).
    accepted : bool
        This step ended the search.

    Examples
    --------
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> s = d.search_path[-1]
    >>> s.accepted, bool(s.max_root < 1.0)
    (True, True)
    """
    a_o: float
    r1_roots: np.ndarray
    max_root: float
    peak_u: float
    accepted: bool


@dataclass(frozen=True, eq=False)
class PolePlacementDesign:
    """Result of :func:`pole_placement` (all polynomials in descending powers of z).

    ``R`` (monic), ``S``, ``T``: controller ``R u = T r - S y``; ``R1``: the factor
    with ``R = (z-1)^i R1 B+``; ``Ao``, ``a_o``, observer degree ``l``; ``model``: the
    :class:`DesiredModel`; ``search_path``: tuple of :class:`SearchStep` (one step for a
    fixed observer); ``report``: :class:`~tuken.design.report.DesignReport`.

    Attributes
    ----------
    b, a, h : ndarray, ndarray, float
        The plant and the sampling period [s].
    tau, integrator, cancel_zeros
        The design options.
    R, S, T : ndarray
        The controller R u = T r - S y.
    R1, Ao, a_o, observer_degree
        R's free factor, the observer polynomial, its pole and degree.
    model : DesiredModel
    search_path : tuple of SearchStep
    report : DesignReport
    search_succeeded : bool
        The observer search found an acceptable a_o.
    notes : tuple of str

    Examples
    --------
    >>> d = pole_placement([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> d.report.implementable, bool(np.isclose(np.polyval(d.R, 1.0), 0.0))   # integrator in R
    (True, True)
    """
    b: np.ndarray
    a: np.ndarray
    h: float
    tau: float | None
    integrator: bool
    cancel_zeros: object
    R: np.ndarray
    S: np.ndarray
    T: np.ndarray
    R1: np.ndarray
    Ao: np.ndarray
    a_o: float
    observer_degree: int
    model: DesiredModel
    search_path: tuple
    report: DesignReport
    search_succeeded: bool = True
    notes: tuple = field(default=())

    @property
    def implementable(self) -> bool:
        """Shortcut for ``report.implementable``."""
        return self.report.implementable

    def closed_loop(self, plant, smith=None, *, mismatch_path: str = "reference", feedforward=None, gd=None):
        """The real loop of this controller around ``plant`` (:func:`tuken.design.report.close_loop`):
        poles, margins, ``implementable`` false when it is unstable.

        Parameters
        ----------
        plant : control.TransferFunction, control.StateSpace or (b, a[, delay_steps])
            The "true" plant (sampled at :attr:`h` when continuous).
        smith : (b0, a0, k), SmithPredictor or None
            Smith model of the controller (the delay-free design model and its delay).
        mismatch_path, feedforward, gd
            As :func:`~tuken.design.report.close_loop`.

        Returns
        -------
        LoopReport
        """
        from .report import close_loop
        return close_loop(self.R, self.S, self.T, plant, self.h, smith=smith, mismatch_path=mismatch_path,
                          feedforward=feedforward, gd=gd, nominal=self.report)

    def mismatch_scan(self, gains=None, extra_delays=None, smith=None, *, plant=None,
                      mismatch_path: str = "reference"):
        """Stability of the real loop over plant gain factors and extra delays
        (:func:`tuken.design.report.mismatch_scan`; ``.plot()`` draws the map).

        Parameters
        ----------
        gains, extra_delays : array_like, optional
            Gain factors and extra delays [samples].
        smith : (b0, a0, k) or None
            Smith model; the nominal plant is then ``b0/a0 z^-k`` unless ``plant`` is given.
        plant : optional
            Nominal plant (default: the Smith model, else the design plant ``b/a``).
        mismatch_path : "reference" or "feedback"

        Returns
        -------
        MismatchScan
        """
        from .report import mismatch_scan
        if plant is None:
            plant = (self.b, self.a) if smith is None else (smith[0], smith[1], smith[2])
        return mismatch_scan(self.R, self.S, self.T, plant, self.h, gains, extra_delays, smith=smith,
                             mismatch_path=mismatch_path)

    @property
    def Am(self):
        return self.model.Am

    @property
    def Bm(self):
        return self.model.Bm

    # ---- python-control views (dt = h)
    def _tf(self, num, den):
        import control
        return control.tf(trim(np.asarray(num, float)), trim(np.asarray(den, float)), self.h)

    @property
    def plant_tf(self):
        """Plant ``B/A`` (delay steps included in A) as ``control.TransferFunction``."""
        return self._tf(self.b, self.a)

    @property
    def controller_tf(self):
        """``(feedforward T/R, feedback S/R)``: ``u = T/R r - S/R y``."""
        return self._tf(self.T, self.R), self._tf(self.S, self.R)

    @property
    def _ac(self):
        return polyadd(polymul(self.a, self.R), polymul(self.b, self.S))

    @property
    def closed_loop_tf(self):
        """Reference to output ``B T/(A R + B S)`` (= Bm/Am for a correct design)."""
        return self._tf(polymul(self.b, self.T), self._ac)

    @property
    def sensitivity_tf(self):
        """Output sensitivity ``A R/(A R + B S)`` = 1/(1 + L)."""
        return self._tf(polymul(self.a, self.R), self._ac)

    @property
    def complementary_sensitivity_tf(self):
        """``B S/(A R + B S)`` = L/(1 + L)."""
        return self._tf(polymul(self.b, self.S), self._ac)

    @property
    def loop_tf(self):
        """Loop transfer function ``L = B S/(A R)`` (for ``control.stability_margins``)."""
        return self._tf(polymul(self.b, self.S), polymul(self.a, self.R))

    def plot(self, fig=None, label=None):
        """Step response and control signal (delegates to ``report.plot``)."""
        return self.report.plot(fig=fig, label=label)

    def plot_search(self, fig=None):
        """Largest |root of R1| (and peak |u| if computed) against a_o along the search."""
        import matplotlib.pyplot as plt
        if fig is None:
            fig, _ = plt.subplots(figsize=(6, 3.5))
        ax = fig.axes[0]
        ao = [s.a_o for s in self.search_path]
        ax.plot(ao, [s.max_root for s in self.search_path], "o-", ms=3,
                label="max |root of R1|")
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_xlabel("observer zero a_o")
        ax.set_ylabel("max |root of R1|")
        pu = [s.peak_u for s in self.search_path]
        if np.any(np.isfinite(pu)):
            ax2 = ax.twinx()
            ax2.plot(ao, pu, "s-", color="C1", ms=3, label="peak |u|")
            ax2.set_ylabel("peak |u| (disturbance step)")
        ax.grid(True, alpha=0.3)
        return fig

    def controller(self, **kwargs):
        """An :class:`~tuken.design.controller.RSTController` running this design."""
        from tuken.design.controller import RSTController
        return RSTController(self.R, self.S, self.T, **kwargs)

    def _repr_html_(self):
        return self.report._repr_html_()


def _validate_plant(b, a, h, tau, am):
    b = as_poly(b, "b")
    a = as_poly(a, "a")
    if len(a) < 2:
        raise ValueError("a must have degree >= 1")
    if len(a) - 1 > MAX_PLANT_DEGREE:
        raise ValueError(f"deg a = {len(a) - 1} exceeds MAX_PLANT_DEGREE = {MAX_PLANT_DEGREE} (a long "
                         "delay folded into A?): design the delay-free plant and use a SmithPredictor")
    if a[0] != 1.0:
        if a[0] == 0.0:
            raise ValueError("a has a zero leading coefficient")
        b = b / a[0]
        a = a / a[0]
    if b.size == 1 and b[0] == 0.0:
        raise ValueError("b is the zero polynomial: the plant has no gain")
    ratio = float(np.max(np.abs(b)) / np.max(np.abs(a)))
    if not 1.0 / MAX_SCALE_RATIO <= ratio <= MAX_SCALE_RATIO:
        raise ValueError(f"b is ill-scaled against a (max|b|/max|a| = {ratio:.3g} outside "
                         f"[1e-12, 1e12]): rescale the plant's units before designing")
    if len(b) >= len(a):
        raise ValueError(
            f"the plant must be strictly proper (deg b < deg a), got deg b = {len(b) - 1} >= deg a = "
            f"{len(a) - 1}: a biproper plant (a direct feedthrough, e.g. the ZOH sampling of a continuous "
            "plant with deg num = deg den) cannot be placed; include the one-sample computational delay "
            "(multiply a by z)")
    if not (isinstance(h, (int, float, np.floating)) and np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be a positive number of seconds, got {h}")
    if am is None and not (isinstance(tau, (int, float, np.floating))
                           and np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be a positive time constant in seconds, got {tau}")
    return b, a


def pole_placement(b, a=None, h: float | None = None, tau: float | None = 0.25, integrator: bool = True,
                   cancel_zeros=False, observer="search", max_control: float | None = None,
                   *, am=None, observer_degree: int | None = None,
                   observer_step: float = OBSERVER_STEP, observer_max: float = 0.99,
                   n_step: int = 26, root_tol: float = 0.0) -> PolePlacementDesign:
    """RST pole-zero placement with the modified observer search (Sections 5.2-5.3).

    Parameters
    ----------
    b, a : array_like, or b a ``control.TransferFunction`` or ``control.StateSpace`` and a None
        Delay-free z-domain plant ``B(z)/A(z)``, descending powers. ``a`` is normalised
        to monic if it is not; ``deg b < deg a`` is required.  Or the plant as a
        python-control ``TransferFunction``: discrete (``h`` = its ``dt``), or continuous
        with ``h`` (sampled by the ZOH; a ``delay_s`` attribute becomes ``z^-d`` folded
        into A, see :func:`plant_polynomials`).
    h : float
        Sampling period [s].
    tau : float
        Desired closed-loop time constant [s]; ``Am = (z - exp(-h/tau))^n``. The text
        states 0.25 s (Section 5.3.1); the ONESHOT listing's ``design`` uses 0.30 s
        (``tau=exp(-h/0.30)``), ENGINE's uses 0.25 s. Ignored when ``am`` is given.
    integrator : bool
        Include ``(z - 1)`` in ``R`` (Eq 5.6).
    cancel_zeros : bool or "stable"
        Cancel all process zeros (Section 5.3.1 step 2), none, or only those strictly
        inside the unit circle.
    observer : "search", "pole" or float
        ``"search"``: the modified algorithm (a_o = 0, 0.01, ... up to
        ``observer_max``); ``"pole"``: ``a_o`` equal to the desired pole ``a`` (what the
        listing's ``control2i``, ``control2ic``, ``control3ic`` hard-code); a float:
        that fixed ``a_o`` (``0.0`` is the dead-beat observer of Eqs 6.12-6.14).
    max_control : float, optional
        Step 7: also require peak |u| <= max_control for a unit output-disturbance
        step (the reference-step peak does not depend on a_o, see module docstring).
    am : array_like, optional
        Explicit monic desired characteristic polynomial of degree n (e.g.
        :func:`second_order_poles` for the listing's no-integrator routines).
    observer_degree : int, optional
        Override ``l`` (default: Eq 5.21 with an integrator, A&W minimum without).
    root_tol : float
        R1 roots must satisfy ``|root| < 1 - root_tol``.

    Returns
    -------
    PolePlacementDesign
        Never raises for a design that cannot be implemented: the report says
        ``implementable=False`` and why (unstable R, non-causal, common factor, search
        exhausted, ``max_control`` unmet). Bad *input* raises ValueError/TypeError.
        Its ``controller_tf``, ``closed_loop_tf``, ``sensitivity_tf`` (and
        ``loop_tf``, ``complementary_sensitivity_tf``, ``plant_tf``) are
        ``control.TransferFunction`` objects with ``dt = h``.

    Examples
    --------
    Astrom & Wittenmark, *Adaptive Control*, Example 3.1: G(s) = 1/(s(s+1)), h = 0.5 s,
    closed loop omega = 1 rad/s, zeta = 0.7, process zero cancelled:

    >>> import control
    >>> G = control.tf([1], [1, 1, 0])
    >>> d = pole_placement(G, h=0.5, am=second_order_poles(0.5, 0.7, 1.0), integrator=False,
    ...                    cancel_zeros=True, observer=0.0)
    >>> np.round(d.R, 4), np.round(d.S, 4), np.round(d.T, 4)
    (array([1.    , 0.8467]), array([ 2.6852, -1.0321]), array([1.6531, 0.    ]))
    >>> np.round(control.dcgain(d.closed_loop_tf), 6)
    np.float64(1.0)
    """
    import control
    if isinstance(b, (control.TransferFunction, control.StateSpace)):
        if a is not None:
            raise TypeError("with a TransferFunction or StateSpace plant give the sampling period as h=..., not a")
        b, a, h, d = plant_polynomials(b, h)
        if d:
            a = np.concatenate([as_poly(a, "a"), np.zeros(d)])
    elif a is None or h is None:
        raise TypeError("pole_placement needs (b, a, h) arrays or a TransferFunction plant")
    b, a = _validate_plant(b, a, h, tau, am)
    if not (isinstance(observer, str) and observer in ("search", "pole")):
        try:
            observer = float(observer)
        except (TypeError, ValueError):
            raise ValueError(f"observer must be 'search', 'pole' or a number, got {observer!r}")
        if not -1.0 < observer < 1.0:
            raise ValueError(f"a fixed observer zero must lie in (-1, 1), got {observer}")
    if max_control is not None and not max_control > 0:
        raise ValueError(f"max_control must be positive, got {max_control}")
    n = len(a) - 1
    model = desired_model(b, a, h, tau, cancel_zeros, am)
    bplus, bminus = model.Bplus, model.Bminus
    nbp = len(bplus) - 1
    if observer_degree is None:
        l = 2 * n - (len(model.Am) - 1) - nbp - (0 if integrator else 1)
    else:
        l = int(observer_degree)
    l = max(l, 0)
    a_prime = polymul(a, [1.0, -1.0]) if integrator else a
    deg_s = len(a_prime) - 2
    deg_c = l + len(model.Am) - 1
    deg_r1 = deg_c - (len(a_prime) - 1)
    reasons = []
    notes = []

    # ---- Sylvester matrix (independent of a_o): factorise once
    M = None
    cr = common_roots(a_prime, bminus, 1e-6)
    if deg_r1 < 0:
        reasons.append(f"observer degree {l} too low: deg(Ao Am) < deg A(z-1)^i")
    elif cr.size:
        reasons.append(f"A{'(z-1)' if integrator else ''} and B- have a common factor at "
                       f"z = {np.round(cr, 4).tolist()}: Diophantine equation not solvable")
    else:
        M = sylvester(a_prime, bminus, deg_r1, deg_s)
        if M.shape[0] != M.shape[1]:
            reasons.append(f"degree structure gives a non-square Sylvester system {M.shape}")
            M = None
    if M is not None:
        cond = float(np.linalg.cond(M))
        if not cond < 1e14:
            reasons.append(f"Sylvester matrix ill-conditioned (cond = {cond:.3g}): the plant is "
                           "numerically degenerate (near-common factor or bad scaling)")
        try:
            Minv = np.linalg.inv(M)
        except np.linalg.LinAlgError:
            reasons.append("singular Sylvester matrix")
            M = None
    if M is None:
        nanp = np.full(n + 1, np.nan)
        rep = DesignReport(b=b, a=a, R=nanp, S=nanp, T=nanp, Am=model.Am, Bm=model.Bm,
                           a_o=float("nan"), h=float(h), implementable=False,
                           reasons=tuple(reasons), closed_loop_poles=np.zeros(0, complex),
                           controller_poles=np.zeros(0, complex), identity_error=float("nan"),
                           n_step=n_step, title="RST design (failed)")
        return PolePlacementDesign(b=b, a=a, h=float(h), tau=tau, integrator=integrator,
                                   cancel_zeros=cancel_zeros, R=nanp, S=nanp, T=nanp,
                                   R1=np.full(max(deg_r1, 0) + 1, np.nan), Ao=np.ones(1),
                                   a_o=float("nan"), observer_degree=l, model=model,
                                   search_path=(), report=rep, search_succeeded=False)

    rows = M.shape[0]
    bplus_roots = roots(bplus)
    bplus_ok = bool(np.all(np.abs(bplus_roots) < 1.0))

    def solve(ao):
        ao_poly = polypow(np.array([1.0, -ao]), l)
        c = polymul(ao_poly, model.Am)
        rhs = np.pad(c, (rows - len(c), 0))
        sol = Minv @ rhs
        r1 = sol[:deg_r1 + 1]
        s = sol[deg_r1 + 1:]
        return ao_poly, r1, s, float(np.max(np.abs(M @ sol - rhs)))

    def assemble(ao_poly, r1, s):
        R = polymul(bplus, r1)
        if integrator:
            R = polymul(R, [1.0, -1.0])
        T = polymul(model.Bm_star, ao_poly)
        return R, s, T

    # ---- observer selection
    path = []
    succeeded = True
    if observer == "search":
        k = 0
        kmax = int(round(observer_max / observer_step))
        if not bplus_ok:
            notes.append("cancelled zeros outside the unit circle make R unstable for "
                         "every a_o; search skipped")
        ref_peak = None
        while True:
            ao = round(k * observer_step, 12)
            ao_poly, r1, s, res = solve(ao)
            rr = roots(r1)
            mr = float(np.max(np.abs(rr))) if rr.size else 0.0
            ok = mr < 1.0 - root_tol
            pu = float("nan")
            if ok and max_control is not None:
                R, S, T = assemble(ao_poly, r1, s)
                y, u, yd, ud = closed_loop_step(b, a, R, S, T, n_step)
                pu = float(np.max(np.abs(ud)))
                if ref_peak is None:
                    ref_peak = float(np.max(np.abs(u)))
                ok = pu <= max_control
            done = (ok and bplus_ok) or not bplus_ok or k >= kmax
            path.append(SearchStep(a_o=ao, r1_roots=rr, max_root=mr, peak_u=pu,
                                   accepted=bool(ok and bplus_ok)))
            if done:
                succeeded = bool(ok and bplus_ok)
                break
            k += 1
        if not succeeded and bplus_ok:
            reasons.append(f"observer search exhausted: no a_o in [0, {observer_max}] "
                           "gives " + ("all roots of R1 inside the unit circle"
                                       if not path[-1].max_root < 1.0 - root_tol
                                       else f"peak |u| <= max_control={max_control}"))
        if ref_peak is not None and max_control is not None and ref_peak > max_control:
            notes.append(f"reference-step peak |u| = {ref_peak:.4g} exceeds max_control; "
                         "it does not depend on a_o")
    else:
        ao = float(model.pole if observer == "pole" else observer)
        if observer == "pole" and model.pole is None:
            raise ValueError("observer='pole' needs Am = (z-a)^n (tau given, am=None)")
        ao_poly, r1, s, res = solve(ao)
        rr = roots(r1)
        mr = float(np.max(np.abs(rr))) if rr.size else 0.0
        pu = float("nan")
        if max_control is not None:
            R, S, T = assemble(ao_poly, r1, s)
            pu = float(np.max(np.abs(closed_loop_step(b, a, R, S, T, n_step)[3])))
        path.append(SearchStep(a_o=ao, r1_roots=rr, max_root=mr, peak_u=pu,
                               accepted=mr < 1.0 - root_tol))
    ao = path[-1].a_o
    ao_poly, r1, s, res = solve(ao)
    R, S, T = assemble(ao_poly, r1, s)
    R = R / R[0]  # R1 is monic by construction; guard round-off

    # ---- implementability
    rr1 = path[-1].r1_roots
    if rr1.size and np.max(np.abs(rr1)) >= 1.0:
        reasons.append("unstable controller: R1 has root(s) "
                       f"{np.round(rr1[np.abs(rr1) >= 1.0], 4).tolist()} on/outside the unit circle")
    if not bplus_ok:
        reasons.append("unstable controller: cancelled process zero(s) "
                       f"{np.round(bplus_roots[np.abs(bplus_roots) >= 1.0], 4).tolist()} "
                       "on/outside the unit circle become poles of R")
    if max_control is not None and observer != "search" and not path[-1].peak_u <= max_control:
        reasons.append(f"peak |u| {path[-1].peak_u:.4g} > max_control={max_control}")
    if len(trim(S)) > len(R) or len(trim(T)) > len(R):
        reasons.append("non-causal controller: deg S or deg T exceeds deg R")
    ac = polyadd(polymul(a, R), polymul(b, S))
    clp = roots(ac)
    if clp.size and np.max(np.abs(clp)) >= 1.0:
        reasons.append("closed loop unstable (observer or desired pole outside unit circle)")
    lhs = polymul(b, T, model.Am)
    rhs = polymul(model.Bm, ac)
    lhs, rhs = np.pad(lhs, (max(0, len(rhs) - len(lhs)), 0)), np.pad(rhs, (max(0, len(lhs) - len(rhs)), 0))
    scale = max(np.max(np.abs(lhs)), np.max(np.abs(rhs)), 1e-300)
    ident = float(np.max(np.abs(lhs - rhs)) / scale)
    if ident > 1e-6:
        reasons.append(f"closed-loop identity B T/(A R + B S) = Bm/Am violated ({ident:.2e})")
    # dedupe while keeping order
    reasons = list(dict.fromkeys(reasons))
    title = (f"RST design: n={n}, {'integrator' if integrator else 'no integrator'}, "
             f"{'cancel' if cancel_zeros else 'no cancel'}, a_o={ao:.2f}")
    rep = DesignReport(b=b, a=a, R=R, S=S, T=T, Am=model.Am, Bm=model.Bm, a_o=ao,
                       h=float(h), implementable=not reasons, reasons=tuple(reasons),
                       closed_loop_poles=clp, controller_poles=roots(R),
                       identity_error=ident, diophantine_residual=res,
                       diophantine_cond=cond, n_step=n_step, title=title,
                       notes=tuple(notes))
    return PolePlacementDesign(b=b, a=a, h=float(h), tau=tau, integrator=integrator,
                               cancel_zeros=cancel_zeros, R=R, S=S, T=T, R1=r1,
                               Ao=ao_poly, a_o=ao, observer_degree=l, model=model,
                               search_path=tuple(path), report=rep,
                               search_succeeded=succeeded, notes=tuple(notes))
