"""Feedforward compensator for the measured load disturbance (Section 5.5, ``feedcom``).

Plant (Fig. 5.5): ``y = Gp(z) z^-k u + Gd(z) z^-kd d`` with ``Gp = B/A`` the
throttle-torque model and ``Gd = D/C`` the reference-speed-torque model. The ideal
compensator ``Cd = Gd z^-kd / (Gp z^-k)`` (Eq 5.26) is applied as ``u_ff = -Cd d``
(the listing adds ``DIS = +Cd DE`` with ``DE = speed-reference change``; its
identification used ``-DE`` as the disturbance input, so the sign is the same).

Design rules (Section 5.5.1 as the listing ``feedcom`` really applies them):

1. **Perfect cancellation** ``Cd = Gd(z)/Gp(z)`` (Eq 5.27/5.29) when the zeros of
   ``Gp(z)`` pass the zero test.
2. Otherwise the **continuous ratio** ``Cd = Xi[Gd(s)/Gp(s)]`` (Eq 5.28), discretised
   with ZOH; when the ratio is improper, extra fast poles at ``s = -fast_pole``
   (the listing uses 50 rad/s: ``(s+50)`` or ``(s+50)^2 = s^2+100s+2500``), with unit
   static gain, are appended (Eq 5.30).
3. Ratios above third order are discretised by Tustin (``tustin24``...``tustin55``).

Zero test (``zero_test="listing"``, default): ``feedcom`` computes, for a second-order
``Gp(z)``, ``zero=-b2/b1``, replaces it by 2 when ``zero < -0.9`` and cancels only when
``zero <= 1``: it cancels real zeros in ``[-0.9, 1]`` -- a margin against the ringing of
zeros near ``z = -1`` (the "underdamped zero" of Section 6.1) -- and it accepts a zero
exactly on the unit circle at ``+1``. For a third-order ``Gp(z)`` it tests ``|root| <= 1``
of ``z^2 + (b2/b1) z + b3/b1`` (after the shortcut ``|b2/(2 b1)| > 1`` => fail) with no
``-0.9`` margin. A first-order ``Gp(z)`` has no zero and is always cancelled.
``zero_test="unit_circle"`` is the text's rule: cancel when every zero has ``|z| < 1``.

Listing errors (see ``book/findings/findings_design.md``): in the branch ``nden=2, ndden=1``
(second-order throttle model, first-order speed model) with a failed zero test both
sub-cases build the *reciprocal* ratio -- the plant's numerator gain ``pn1`` over the
speed model's ``dn1`` and the speed model's denominator ``dd1, dd2`` (which does not
exist for a first-order model) over the plant's -- i.e. the two models are swapped; the
``nnum=1`` sub-case also passes ``bc`` for ``bc2`` to ``convert2``. The branch
``nden=2, ndden=2, nnum=1, ndnum=1`` writes the ``convert5`` numerator into
``cb1..cb3`` and then uses undefined ``bc1..bc3``; ``tustin34`` is called with ``cbd``
for ``cb4`` in ``nden=2, ndden=3``. Sections 5.5.1/5.5.2 also state the zero test the
wrong way round ("does not have any zero inside the unit circle" -> cancellation).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from tuken.design._discrete import tustin, zoh
from tuken.poly import as_poly, from_roots, polymul, polypow, roots, trim

__all__ = ["FeedforwardDesign", "feedforward", "zero_test", "cancel_common_roots"]


def cancel_common_roots(num, den, tol: float = 1e-7):
    """Remove common roots of ``num`` and ``den`` (within ``tol`` relative)."""
    num = trim(as_poly(num, "num"))
    den = trim(as_poly(den, "den"))
    rn = list(roots(num))
    rd = list(roots(den))
    changed = False
    for r in list(rn):
        for j, q in enumerate(rd):
            if abs(r - q) <= tol * (1 + abs(r)):
                rn.remove(r)
                rd.pop(j)
                changed = True
                break
    if not changed:
        return num, den
    kn = num[0]
    kd = den[0]
    return kn * from_roots(rn), kd * from_roots(rd)


def zero_test(b, rule: str = "listing") -> tuple[bool, str]:
    """Can the zeros of ``Gp(z) = B/A`` be cancelled?  Returns ``(ok, explanation)``.

    ``rule="listing"``: the test ``feedcom`` applies (see module docstring);
    ``"unit_circle"``: every zero strictly inside the unit circle.

    Parameters
    ----------
    b : array_like
        Numerator B(z) of the discretised process model, descending powers of z.
    rule : {"listing", "unit_circle"}
        The test (above).

    Returns
    -------
    ok : bool
        The zeros may be cancelled.
    explanation : str

    Raises
    ------
    ValueError
        Unknown ``rule``.

    Examples
    --------
    >>> zero_test([0.081, 0.064], "unit_circle")[0], zero_test([0.064, 0.081], "unit_circle")[0]
    (True, False)
    """
    b = as_poly(b, "b")
    z = roots(b)
    if z.size == 0:
        return True, "Gp(z) has no zeros"
    if rule == "unit_circle":
        ok = bool(np.all(np.abs(z) < 1.0))
        return ok, f"zeros {np.round(z, 4).tolist()} " + ("inside" if ok else "not all inside") + " the unit circle"
    if rule != "listing":
        raise ValueError(f"zero_test rule must be 'listing' or 'unit_circle', got {rule!r}")
    if z.size == 1:
        zr = float(np.real(z[0]))
        ok = -0.9 <= zr <= 1.0
        return ok, (f"zero {zr:.4f} " + ("in" if ok else "outside") +
                    " [-0.9, 1] (feedcom: zero=-b2/b1; zero<-0.9 -> 2; cancel if zero<=1)")
    if z.size == 2:
        ss1 = b[1] / b[0]
        if abs(0.5 * ss1) > 1.0:
            return False, "|b2/(2 b1)| > 1 (feedcom shortcut): a zero outside the unit circle"
        ok = bool(np.all(np.abs(z) <= 1.0))
        return ok, f"zeros {np.round(z, 4).tolist()} |z|<=1: {ok} (feedcom third-order test)"
    ok = bool(np.all(np.abs(z) <= 1.0))
    return ok, f"zeros {np.round(z, 4).tolist()} |z|<=1: {ok} (order > 3: not in the listing)"


@dataclass(frozen=True, eq=False)
class FeedforwardDesign:
    """Feedforward compensator ``Cd(z) = num/den`` (descending powers, ``den`` monic).

    ``delay``: extra pure delay in samples (``kd - k`` of Eq 5.26, 0 when negative --
    a compensator cannot anticipate); ``kind``: ``"cancellation"``,
    ``"continuous_ratio"`` or ``"continuous_ratio_fast_poles"``; ``method``: ``"zoh"``
    or ``"tustin"``; ``gp_z``/``gd_z``: the discretised models ``(num, den)``;
    ``zero_test``: explanation of the zero test; ``stable``: all poles of Cd inside the
    unit circle.

    Attributes
    ----------
    num, den : ndarray
        Cd(z), descending powers of z, ``den`` monic.
    h : float
        Sampling period [s].
    delay : int
        Extra pure delay [samples].
    kind, method : str
        Design kind and discretisation (above).
    gp_z, gd_z : (ndarray, ndarray)
        The discretised process and disturbance models.
    zero_test : str
        Explanation of the zero test.
    stable : bool
        All poles of Cd inside the unit circle.
    notes : tuple of str

    Examples
    --------
    >>> ff = feedforward(([5.55], [1.0, 3.76, 4.34]), ([4.15], [1.0, 3.76, 4.34]), 0.2)
    >>> ff.kind, ff.stable, round(float(np.polyval(ff.num, 1.0) / np.polyval(ff.den, 1.0)), 4)
    ('cancellation', True, 0.7477)
    """
    num: np.ndarray
    den: np.ndarray
    h: float
    delay: int
    kind: str
    method: str
    gp_z: tuple
    gd_z: tuple
    zero_test: str
    stable: bool
    notes: tuple = field(default=())

    @property
    def tf(self):
        """``Cd(z) z^-delay`` as ``control.TransferFunction`` (dt = h)."""
        import control
        return control.tf(self.num, np.concatenate([self.den, np.zeros(self.delay)]), self.h)

    def filter(self, d):
        """``Cd(z) z^-delay d`` for a sequence ``d`` (zero initial state)."""
        d = np.asarray(d, float)
        n = len(self.den)
        num = np.pad(self.num, (n - len(self.num), 0))
        out = signal.lfilter(num, self.den, d)
        if self.delay:
            out = np.r_[np.zeros(self.delay), out[:-self.delay]]
        return out

    def residual_step(self, n: int = 26, k: int = 0, kd: int = 0) -> np.ndarray:
        """Output left by a unit disturbance step: ``(Gd z^-kd - Gp z^-k Cd) d``."""
        d = np.ones(n)
        uff = -self.filter(d)
        bp, ap = self.gp_z
        bd, ad = self.gd_z
        yp = signal.lfilter(np.pad(bp, (len(ap) - len(bp), 0)), ap, uff)
        yd = signal.lfilter(np.pad(bd, (len(ad) - len(bd), 0)), ad, d)
        sh = lambda x, m: np.r_[np.zeros(m), x[:len(x) - m]] if m else x
        return sh(yd, kd) + sh(yp, k)

    def plot(self, n: int = 26, k: int = 0, kd: int = 0):
        """Disturbance step without and with the compensator (returns the Figure)."""
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        t = np.arange(n) * self.h
        bd, ad = self.gd_z
        yd = signal.lfilter(np.pad(bd, (len(ad) - len(bd), 0)), ad, np.ones(n))
        if kd:
            yd = np.r_[np.zeros(kd), yd[:n - kd]]
        ax.step(t, yd, where="post", label="no feedforward")
        ax.step(t, self.residual_step(n, k, kd), where="post", label=f"with Cd ({self.kind})")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("torque from unit disturbance step")
        ax.grid(True, alpha=0.3)
        ax.legend()
        return fig


def _tf_arg(g, g_z, delay, h, name):
    """(num, den) pair, discrete pair, delay and 'discrete only' flag from a model argument."""
    import control
    if not isinstance(g, control.TransferFunction):
        return g, g_z, delay, False
    if g.ninputs != 1 or g.noutputs != 1:
        raise ValueError(f"{name} must be single-input single-output")
    num, den = np.asarray(g.num[0][0], float), np.asarray(g.den[0][0], float)
    if g.isdtime(strict=True):
        if g.dt is not True and not np.isclose(float(g.dt), float(h)):
            raise ValueError(f"{name} has dt = {g.dt}, but h = {h}")
        return (num, den), (trim(num / den[0]), den / den[0]), delay, True
    d = getattr(g, "delay_s", None)
    return (num, den), g_z, (float(d) if d and not delay else delay), False


def _ratio(gd_num, gd_den, gp_num, gp_den):
    return polymul(gd_num, gp_den), polymul(gd_den, gp_num)


def feedforward(gp, gd, h: float, *, delay_p: float = 0.0, delay_d: float = 0.0,
                zero_rule: str = "listing", fast_pole: float = 50.0,
                max_zoh_order: int = 3, gp_z=None, gd_z=None) -> FeedforwardDesign:
    """Design the feedforward compensator of Section 5.5.1 (Fortran ``feedcom``).

    Parameters
    ----------
    gp, gd : (num, den) or control.TransferFunction
        Continuous-time throttle-torque ``Gp(s)`` and speed-torque ``Gd(s)`` models,
        descending powers of s.  A continuous ``TransferFunction`` may carry its delay as
        the attribute ``delay_s`` (then ``delay_p``/``delay_d`` default to it); a
        discrete one (``dt = h``) is used as ``gp_z``/``gd_z`` directly, and then only the
        exact cancellation (rule 1) is available.
    h : float
        Sampling period [s].
    delay_p, delay_d : float
        Time delays [s] of the two paths; the compensator gets the extra delay
        ``round(delay_d/h) - round(delay_p/h)`` samples when that is >= 0 (the listing
        ignores delays here).
    zero_rule : "listing" | "unit_circle"
        See :func:`zero_test`.
    fast_pole : float
        Extra pole location [rad/s] used to make an improper ratio proper (listing: 50).
    max_zoh_order : int
        Ratios of higher order are discretised with Tustin (listing: 3).
    gp_z, gd_z : (num, den), optional
        Discrete models to use instead of the ZOH of ``gp``/``gd`` (e.g. the ENGINE
        listing's rounded constants).

    Returns
    -------
    FeedforwardDesign
        ``.tf``: the compensator ``Cd(z) z^-delay`` as a ``control.TransferFunction``.

    Examples
    --------
    >>> import control
    >>> ff = feedforward(control.tf([4.0], [1.0, 2.0]), control.tf([1.0], [1.0, 1.0]), 0.1)
    >>> ff.kind, round(float(control.dcgain(ff.tf)), 6)
    ('cancellation', 0.5)
    """
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be a positive sampling period in seconds, got {h}")
    discrete_only = False
    gp, gp_z, delay_p, dp_only = _tf_arg(gp, gp_z, delay_p, h, "gp")
    gd, gd_z, delay_d, dd_only = _tf_arg(gd, gd_z, delay_d, h, "gd")
    discrete_only = dp_only or dd_only
    try:
        pn, pd = (as_poly(gp[0], "gp numerator"), as_poly(gp[1], "gp denominator"))
        dn, dd = (as_poly(gd[0], "gd numerator"), as_poly(gd[1], "gd denominator"))
    except (TypeError, IndexError) as exc:
        raise TypeError("gp and gd must be (numerator, denominator) pairs") from exc
    if len(pn) > len(pd) or len(dn) > len(dd):
        raise ValueError("gp and gd must be proper continuous-time models")
    if fast_pole <= 0:
        raise ValueError("fast_pole must be a positive frequency [rad/s]")
    bpz, apz = gp_z if gp_z is not None else zoh(pn, pd, h)
    bdz, adz = gd_z if gd_z is not None else zoh(dn, dd, h)
    bpz, apz, bdz, adz = (np.asarray(x, float) for x in (bpz, apz, bdz, adz))
    k = int(round(delay_p / h))
    kd = int(round(delay_d / h))
    notes = []
    extra = kd - k
    if extra < 0:
        notes.append(f"Gd delay ({kd} samples) shorter than Gp delay ({k}): the ideal "
                     "compensator would need prediction; delay difference ignored")
        extra = 0
    ok, why = zero_test(bpz, zero_rule)
    num_z, den_z = _ratio(bdz, adz, bpz, apz)
    proper_z = len(trim(num_z)) <= len(trim(den_z))
    if discrete_only and not (ok and proper_z):
        raise ValueError("Gp(z) fails the zero test (or Gd/Gp is improper): the continuous-ratio design "
                         "needs continuous gp and gd, not discrete transfer functions")
    if ok and proper_z:
        num, den = cancel_common_roots(num_z, den_z)
        kind, method = "cancellation", "exact"
    else:
        if ok and not proper_z:
            notes.append("Gd(z)/Gp(z) improper: using the continuous ratio")
        num_s, den_s = _ratio(dn, dd, pn, pd)
        num_s, den_s = cancel_common_roots(num_s, den_s)
        rel = len(trim(num_s)) - len(trim(den_s))
        kind = "continuous_ratio"
        if rel > 0:
            fp = polypow(np.array([1.0, fast_pole]), rel)
            den_s = polymul(den_s, fp)
            num_s = num_s * fast_pole ** rel
            kind = "continuous_ratio_fast_poles"
        order = len(trim(den_s)) - 1
        if order <= max_zoh_order:
            num, den = zoh(num_s, den_s, h)
            method = "zoh"
        else:
            num, den = tustin(num_s, den_s, h)
            method = "tustin"
    num = np.asarray(num, float) / den[0]
    den = np.asarray(den, float) / den[0]
    pol = roots(den)
    stable = bool(np.all(np.abs(pol) < 1.0)) if pol.size else True
    if not stable:
        notes.append("compensator has poles on/outside the unit circle: do not apply")
    return FeedforwardDesign(num=trim(num), den=den, h=float(h), delay=extra, kind=kind,
                             method=method, gp_z=(bpz, apz), gd_z=(bdz, adz),
                             zero_test=why, stable=stable, notes=tuple(notes))
