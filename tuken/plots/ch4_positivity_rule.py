"""Chapter 4 lesson: the listing's positivity rule, one record fitted with and without it.

Every ``tmodel1``-``tmodel6`` of the listing (Appendix C) rejects a candidate delay whose fit has
any parameter <= 0 (``if(theta(j).le.0.0) ... err(k)=10.0**10``).  For the models with a
numerator polynomial (3, 5, 6) a positive numerator has its zeros in the left half plane, so
the rule makes a right-half-plane zero impossible.  Without it the least-SSE search over the
delays may pick a short delay and a zero at about ``+2/T`` instead of the dead time ``T``: the
first-order Pade approximation ``e^{-sT} ~ (1 - sT/2)/(1 + sT/2)`` is a right-half-plane zero
at ``2/T``, and a fit can trade one for the other with a similar SSE.  A controller designed
from such a model puts the zero inside its loop, where the Smith predictor expects a delay.

:func:`positivity_lesson` fits one step record of the simulated cell with the listing's
``tmodel`` search (:func:`tuken.ident.search._tmodel`, the ``"pmf-1991"`` estimator) twice:
with the rule and with it switched off; :meth:`PositivityLesson.plot` draws both.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["PositivityFit", "PositivityLesson", "positivity_lesson"]


@dataclass(frozen=True)
class PositivityFit:
    """One fit of the lesson: ``rule`` (the positivity rule on or off), the model's ``num``, ``den``
    (descending powers of s), ``delay_s``, ``sse`` (the listing's window), ``zeros``, ``poles``,
    ``rhp_zeros`` (zeros with a positive real part), ``response`` (the model's step response on
    the record's samples) and ``sse_by_delay`` (the listing's SSE per candidate delay, NaN where
    a candidate was rejected)."""

    rule: bool
    num: np.ndarray
    den: np.ndarray
    delay_s: float
    sse: float
    zeros: np.ndarray
    poles: np.ndarray
    rhp_zeros: np.ndarray
    response: np.ndarray
    sse_by_delay: np.ndarray

    def as_row(self) -> dict:
        """Returns
        -------
        dict
            Rule, delay, SSE, zeros and right-half-plane zeros, rounded for a table.
        """
        def roots(z):
            return ", ".join(f"{v.real:+.2f}" + (f"{v.imag:+.2f}j" if abs(v.imag) > 1e-9 else "")
                             for v in z if v.imag >= -1e-9) or "-"
        return {"positivity rule": "on (the listing)" if self.rule else "off",
                "delay (s)": round(self.delay_s, 2), "SSE": round(self.sse, 1),
                "zeros": roots(self.zeros), "right-half-plane zeros": roots(self.rhp_zeros)}


@dataclass(frozen=True)
class PositivityLesson:
    """The record and its two fits (see :func:`positivity_lesson`)."""

    seed: int
    kind: str
    model: int
    cell: str
    t_s: np.ndarray
    record: np.ndarray
    step_time_s: float
    with_rule: PositivityFit
    without_rule: PositivityFit
    delay_grid_s: np.ndarray
    #: the same structure fitted by the core's ``"pmf"`` estimator (batch least squares; a
    #: candidate needs stable poles only, no positivity rule), for comparison
    core_pmf: PositivityFit | None = None

    def rows(self) -> list[dict]:
        """Returns
        -------
        list of dict
            One row per fit (:meth:`PositivityFit.as_row`).
        """
        rows = [self.with_rule.as_row(), self.without_rule.as_row()]
        if self.core_pmf is not None:
            r = self.core_pmf.as_row()
            r["positivity rule"] = "none (the core's 'pmf' estimator)"
            rows.append(r)
        return rows

    def plot(self):
        """The record and both fitted responses (left), and the SSE per candidate delay (right).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8), gridspec_kw={"width_ratios": [3, 2]})
        t = self.t_s - self.step_time_s
        a.plot(t, self.record, color="0.6", lw=0.8, label="record (baseline y(1) removed)")
        fits = [(self.with_rule, "C0", "rule on"), (self.without_rule, "C3", "rule off")]
        if self.core_pmf is not None:
            fits.append((self.core_pmf, "C2", "'pmf'"))
        for f, c, name in fits:
            lab = (f"{name}: delay {f.delay_s:.2f} s"
                   + (f", zero at {f.rhp_zeros[0].real:+.2f}" if f.rhp_zeros.size else ""))
            a.plot(t, f.response, color=c, lw=1.4, label=lab)
        a.axvline(0.0, color="k", lw=0.5)
        a.set_xlim(-0.5, t[-1])
        a.set_xlabel("time after the step command (s)")
        a.set_ylabel("load torque change (ft-lb)")
        a.set_title(f"model {self.model}, {self.kind} step test, {self.cell} cell, seed {self.seed}", fontsize=10)
        a.legend(fontsize=9, loc="lower right")
        for f, c, m in ((self.with_rule, "C0", "o"), (self.without_rule, "C3", "x")):
            b.semilogy(self.delay_grid_s, f.sse_by_delay, m, color=c, ms=4,
                       label=f"rule {'on' if f.rule else 'off'}")
        b.set_xlabel("candidate delay (s)")
        b.set_ylabel("SSE of the fit (listing window)")
        b.set_title("rejected candidates leave gaps", fontsize=10)
        b.legend(fontsize=9)
        for ax in (a, b):
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=9)
        fig.tight_layout()
        return fig


def _core_fit(y, amplitude, step_index, h, model):
    """The core's ``"pmf"`` fit of the structure (its own baseline, delays and SSE window)."""
    from tuken.ident import identify_step
    from tuken.ident.discretize import sampled_step_response
    c = identify_step(y, amplitude, step_index=step_index, h=h, models=(model,), method="pmf").candidates[0]
    N = y.size
    t = h * np.arange(N)
    num, den = np.asarray(c.num, float), np.asarray(c.den, float)
    resp = sampled_step_response(num, den, t, (step_index - 1) * h + c.delay_s, amplitude)
    # shown against the listing's record (baseline y(1)): add the difference of the baselines
    resp = resp + (float(np.mean(y[:step_index])) - float(y[0]))
    zeros = np.asarray(c.zeros)
    return PositivityFit(False, num, den, float(c.delay_s), float(c.sse), zeros, np.asarray(c.poles),
                         zeros[zeros.real > 0], resp, np.full(30, np.nan))


def _fit(yb, amplitude, step_index, h, model, rule):
    from tuken.ident.discretize import sampled_step_response
    from tuken.ident.search import _ListingFilters, _tmodel
    N = yb.size
    last = N - 30
    den, num, k, err, errs, _ = _tmodel(model, yb, amplitude, step_index, h, 30, last, _ListingFilters(h, 3),
                                        positivity=rule)
    den, num = np.asarray(den, float), np.asarray(num, float)
    t = h * np.arange(N)
    delay = k * h
    poles = np.roots(den)
    if np.all(poles.real < 0) and np.all(np.isfinite(num)):
        resp = sampled_step_response(num, den, t, (step_index - 1) * h + delay, amplitude)
    else:
        resp = np.full(N, np.nan)
    zeros = np.roots(num) if num.size > 1 else np.array([])
    errs = np.where(np.asarray(errs) >= 1e10, np.nan, errs)
    return PositivityFit(bool(rule), num, den, float(delay), float(err), zeros, poles, zeros[zeros.real > 0],
                         resp, errs)


@lru_cache(maxsize=8)
def positivity_lesson(seed: int | None = None, kind: str | None = None, model: int = 6, cell: str = "physical"
                      ) -> PositivityLesson:
    """One step record of the simulated cell fitted by the listing's search with and without the
    positivity rule (and by the core's ``"pmf"`` estimator).

    Parameters
    ----------
    seed : int, optional
        Seed of the simulated cell (the records of ``run_cycle("one-shot", seed=seed)``).  None:
        the first record of seeds 0-9 (throttle before speed) whose fit without the rule has a
        right-half-plane zero, i.e. where the rule matters (seed 0 if none has).
    kind : {"throttle", "speed"}, optional
        The throttle-torque or the speed-torque step test (None: as for ``seed``).
    model : int
        Structure 1-6 (Section 4.4.1); 6 (three poles, two zeros) has the most room for a zero.
    cell : {"physical", "identified"}
        The simulated cell.

    Returns
    -------
    PositivityLesson

    Raises
    ------
    ValueError
        For an unknown ``kind``, ``model`` or ``cell``.
    """
    from tuken.hardware import SimulatedTestCell
    from tuken.ident.models import MODEL_STRUCTURES
    if seed is None or kind is None:
        seeds = range(10) if seed is None else (int(seed),)
        kinds = ("throttle", "speed") if kind is None else (kind,)
        for sd in seeds:
            for kd in kinds:
                les = positivity_lesson(sd, kd, model, cell)
                if les.without_rule.rhp_zeros.size:
                    return les
        return positivity_lesson(seeds[0], kinds[0], model, cell)
    if kind not in ("throttle", "speed"):
        raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    if cell not in ("physical", "identified"):
        raise ValueError(f"cell must be 'physical' or 'identified', got {cell!r}")
    with SimulatedTestCell(seed=int(seed), model=cell) as tc:
        tc.startup()
        rt, rs = tc.step_tests(100, 100)
    rec = rt if kind == "throttle" else rs
    y = np.asarray(rec.y, float)
    yb = y - y[0]
    h, k0 = float(rec.h), int(rec.step_index)
    on = _fit(yb, float(rec.amplitude), k0, h, model, True)
    off = _fit(yb, float(rec.amplitude), k0, h, model, False)
    core = _core_fit(y, float(rec.amplitude), k0, h, model)
    return PositivityLesson(int(seed), kind, int(model), cell, h * np.arange(y.size), yb, (k0 - 1) * h, on, off,
                            h * np.arange(1, 31), core)
