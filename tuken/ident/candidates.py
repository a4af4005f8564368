"""Result objects of the one-shot identification: :class:`Candidate` and :class:`StepIdentification`."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .discretize import sampled_step_response
from .models import resolve_structure, structure_name
from .srivc import ModelView

__all__ = ["Candidate", "StepIdentification", "STEP_CRITERIA"]

#: selection rules of :func:`tuken.ident.identify_step` (``"sse"``: the listing's, its default)
STEP_CRITERIA = ("sse", "bic", "aicc", "aic", "yic")



@dataclass(frozen=True)
class Candidate(ModelView):
    """One identified model: ``num(s)/den(s) * exp(-delay_s s)``.

    Attributes
    ----------
    model : structure 1-6 (Section 4.4.1).  num, den : continuous coefficients,
        descending powers of s, ``den[0] == 1``.  delay_s : delay (s).
    sse : sum of squared errors between the measured (baseline-removed) record and the
        model response over the method's error window (``inf`` if rejected).
    valid : False if the candidate was rejected (listing: a parameter <= 0; default
        methods: unstable or failed).  theta : ``[a1..an, b1..]`` (listing order).
    method, h, n_window : method name, sampling period, error-window length.
    aic, yic, bic, aicc : information criteria (NaN if not computed); see ``identify_step``.
    iterations : SRIVC iterations (0 for the PMF methods).
    P : covariance estimate of :attr:`theta` (SRIVC's, else the output-error one; None if
        rejected); ``se`` its standard errors.  fit, r2, F : fit measures of
        :class:`~tuken.ident.Identification` over the error window.

    Examples
    --------
    >>> import numpy as np
    >>> c = Candidate(2, np.array([6.0]), np.array([1.0, 3.8, 4.5]), 0.4, 12.5)
    >>> c.theta, round(c.gain, 4), round(float(c.damping), 4), c.tf.delay_s
    (array([3.8, 4.5, 6. ]), 1.3333, 0.8957, 0.4)
    >>> c.discretize(0.02).delay_steps
    20
    """

    model: int
    num: np.ndarray
    den: np.ndarray
    delay_s: float
    sse: float
    valid: bool = True
    method: str = "pmf"
    h: float = 0.02
    n_window: int = 0
    aic: float = float("nan")
    yic: float = float("nan")
    iterations: int = 0
    P: np.ndarray | None = field(default=None, repr=False)
    fit: float = float("nan")
    r2: float = float("nan")
    F: float = float("nan")
    bic: float = float("nan")
    aicc: float = float("nan")

    @property
    def order(self) -> int:
        return resolve_structure(self.model)[0]

    @property
    def delay_steps(self) -> float:
        """Delay in sampling periods (may be fractional for refined delays)."""
        return self.delay_s / self.h

    @property
    def poles(self) -> np.ndarray:
        return np.sort_complex(np.roots(self.den))

    @property
    def zeros(self) -> np.ndarray:
        return np.sort_complex(np.roots(self.num)) if self.num.size > 1 else np.array([], dtype=complex)

    @property
    def gain(self) -> float:
        """Steady-state gain b_last / a_last."""
        return float(self.num[-1] / self.den[-1])

    @property
    def stable(self) -> bool:
        return bool(np.all(np.real(self.poles) < 0))

    @property
    def quadratic_factor(self):
        """``(p2, p3)`` of the quadratic factor s^2 + p2 s + p3 of the denominator
        (order 2: the denominator; order 3: after removing the real root the way Fortran
        ``roots`` does); None for first order."""
        if self.order == 1:
            return None
        if self.order == 2:
            return float(self.den[1]), float(self.den[2])
        if self.order > 3:
            return None
        from .discretize import listing_roots
        p1, p2, p3 = listing_roots(*self.den[1:])
        return p2, p3

    @property
    def damping(self) -> float | None:
        """Damping ratio zeta = p2 / (2 sqrt(p3)) of the quadratic factor (the quantity
        Table 6.2's discussion quotes); None if first order or p3 <= 0."""
        q = self.quadratic_factor
        if q is None or q[1] <= 0:
            return None
        return q[0] / (2.0 * np.sqrt(q[1]))

    @property
    def natural_frequency(self) -> float | None:
        """omega_n = sqrt(p3) (rad/s) of the quadratic factor; None where undefined."""
        q = self.quadratic_factor
        if q is None or q[1] <= 0:
            return None
        return float(np.sqrt(q[1]))

    def response(self, t, step_time: float, amplitude: float) -> np.ndarray:
        """Exact sampled response to ``amplitude`` stepped at ``step_time`` (delay added)."""
        return sampled_step_response(self.num, self.den, t, step_time + self.delay_s, amplitude)

    def describe(self) -> str:
        def fmt(v):
            return np.array2string(np.asarray(v), precision=4, suppress_small=True)
        return (f"model {self.model} ({structure_name(self.model)}): num {fmt(self.num)}, den {fmt(self.den)}, "
                f"delay {self.delay_s:.4f} s, SSE {self.sse:.4g}" + ("" if self.valid else " (rejected)"))

    def __repr__(self) -> str:
        return f"Candidate({self.describe()})"


def _fmt_roots(r):
    if len(r) == 0:
        return "&mdash;"
    out = []
    for z in r:
        if abs(z.imag) < 1e-9 * max(1, abs(z)):
            out.append(f"{z.real:.3g}")
        elif z.imag > 0:
            out.append(f"{z.real:.3g} &plusmn; {z.imag:.3g}j")
    return ", ".join(out)


@dataclass(frozen=True)
class StepIdentification:
    """Result of :func:`identify_step`.

    ``candidates``: the best-delay candidate of each model tried (in model order);
    ``best``: the selected one (``criterion``); ``sse_grid``: array (models x delays)
    of the SSE on the delay grid (NaN/inf where rejected), with ``delay_grid_s``;
    ``record``: the baseline-removed measured record; ``t``; ``step_time``.

    Attributes
    ----------
    candidates : tuple of Candidate
        The best-delay candidate of each model tried (in model order).
    best : Candidate or None
        The selected one (``criterion``).
    method, criterion : str
        As given to :func:`~tuken.ident.identify_step`.
    amplitude, h : float
        Step size and sampling period [s].
    step_index : int
        The step follows this (1-based) sample.
    record : ndarray
        The baseline-removed measured record; ``t`` its times [s].
    step_time : float
        t_step = (step_index - 1) h [s].
    delay_grid_s, sse_grid : ndarray
        The delay grid [s] and the (models x delays) SSE on it (inf where rejected).
    baseline : float
        What was subtracted from the record.
    window : (int, int)
        First and last sample of the error window.

    Examples
    --------
    >>> from tuken.ident import identify_step, step_record
    >>> res = identify_step(step_record([6.0], [1.0, 3.8, 4.5], 0.4), 100.0, models=(1, 2), refine_delay=False)
    >>> res.best.model, res.sse_grid.shape, res.select("aic").model
    (2, (2, 31), 2)
    """

    candidates: tuple
    best: Candidate | None
    method: str
    criterion: str
    amplitude: float
    h: float
    step_index: int
    record: np.ndarray
    t: np.ndarray
    step_time: float
    delay_grid_s: np.ndarray
    sse_grid: np.ndarray
    baseline: float
    window: tuple = field(default=(0, 0))

    def __repr__(self) -> str:
        """A rounded one-line summary (the arrays are in the fields; a reader needs the choice)."""
        head = (f"StepIdentification(method={self.method!r}, criterion={self.criterion!r}, "
                f"{len(self.candidates)} candidates")
        b = self.best
        if b is None:
            return head + ", no model selected)"
        return head + f", selected model {b.model}: delay {b.delay_s:.3g} s, SSE {b.sse:.4g})"

    def candidate(self, model: int) -> Candidate:
        for c in self.candidates:
            if c.model == model:
                return c
        raise KeyError(f"model {model} was not identified")

    def select(self, criterion: str = "sse") -> Candidate | None:
        """Best valid candidate by ``"sse"``, ``"bic"``, ``"aicc"``, ``"aic"`` or ``"yic"`` (smallest wins)."""
        if criterion not in STEP_CRITERIA:
            raise ValueError(f"criterion must be one of {STEP_CRITERIA}, got {criterion!r}")
        ok = [c for c in self.candidates if c.valid and np.isfinite(getattr(c, criterion))]
        if not ok:
            return None
        return min(ok, key=lambda c: getattr(c, criterion))

    @property
    def validation(self):
        """Residual tests of :attr:`best` over its error window (:func:`tuken.ident.validate`;
        None when no model was selected).  Reported, never warned: the records of the cell carry
        coloured noise by design, so the whiteness test fails on them as the listing's estimator
        expects, and a step input gives the cross-correlation test no information."""
        if self.best is None:
            return None
        lo, hi = self.window
        sel = slice(max(int(lo) - 1, 0), int(hi) + 1)
        e = (self.record - self.best.response(self.t, self.step_time, self.amplitude))[sel]
        u = np.where(self.t >= self.step_time - 1e-12, self.amplitude, 0.0)[sel]
        from .validation import validate
        return validate(e, u, method=self.method, scale=float(np.std(self.record[sel])))

    def plot(self, models=None, ax=None):
        """Measured record and candidate responses (like Figs 6.1/6.2).  Returns the Figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(7, 4))
        else:
            fig = ax.figure
        ax.plot(self.t, self.record, ".", ms=3, color="0.4", label="measured (baseline removed)")
        chosen = self.candidates if models is None else [self.candidate(m) for m in models]
        for c in chosen:
            if not c.valid:
                continue
            yhat = c.response(self.t, self.step_time, self.amplitude)
            lw = 2.2 if (self.best is not None and c.model == self.best.model) else 1.0
            ax.plot(self.t, yhat, lw=lw, label=f"model {c.model}, Td={c.delay_s:.2f} s, SSE={c.sse:.3g}")
        ax.axvline(self.step_time, color="k", lw=0.5, ls=":")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("output change")
        ax.set_title(f"One-shot identification ({self.method}); selected: "
                     f"{'none' if self.best is None else f'model {self.best.model:d}'}")
        ax.legend(fontsize=7)
        return fig

    def _repr_html_(self) -> str:
        head = ("<tr><th>Case</th><th>n</th><th>T<sub>d</sub> (s)</th><th>a1</th><th>a2</th><th>a3</th>"
                "<th>b1</th><th>b2</th><th>b3</th><th>SSE</th><th>AIC</th><th>YIC</th>"
                "<th>poles</th><th>zeros</th><th>&zeta;</th><th>&omega;<sub>n</sub></th></tr>")
        rows = []
        for c in self.candidates:
            n, m = resolve_structure(c.model)
            a = (list(c.den[1:]) + [None] * (3 - n))[:3]
            b = (list(c.num) + [None] * (3 - (m + 1)))[:3]
            cells = [f"{c.model}{'*' if self.best is not None and c is self.best else ''}", str(n),
                     f"{c.delay_s:.3f}"]
            cells += ["&mdash;" if v is None else f"{v:.4g}" for v in a + b]
            cells += [f"{c.sse:.4g}" if c.valid else "rejected", f"{c.aic:.4g}", f"{c.yic:.4g}",
                      _fmt_roots(c.poles), _fmt_roots(c.zeros),
                      "&mdash;" if c.damping is None else f"{c.damping:.3f}",
                      "&mdash;" if c.natural_frequency is None else f"{c.natural_frequency:.3f}"]
            rows.append("<tr>" + "".join(f"<td>{x}</td>" for x in cells) + "</tr>")
        return (f"<table><caption>identify_step, method {self.method!r}, selection by {self.criterion}"
                f" (* = selected)</caption>{head}{''.join(rows)}</table>")
