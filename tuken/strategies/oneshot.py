"""Self-tuning control with one-shot estimation and design (Sections 4.4.1, 5.3.1, 6.1).

``PROGRAM ONESHOT``: two open-loop step tests at idle (``IDENT``: a 100-count throttle
step and a 100 rpm speed-reference step, 50 Hz, 500 samples, step after sample 250),
structure and delay search over the six PMF models (``parest``), control period from
the estimated throttle delay (the ``KDEL``/``FSAMPLE`` table, :func:`control_timing`),
pole-zero placement with integrator, with or without cancellation of the process zeros
(``design``/``control*``), feedforward compensator (``feedcom``), and then the cycle
with these fixed parameters, the Smith predictor and the actuator limits.

Differences from the listing (documented, see ``book/findings/findings_strategies.md``):

* anti-reset windup as Section 5.6 describes it (the listing has none:
  ``ISS = CON1 + DIS`` keeps the unlimited command) -- ``antiwindup=False`` restores
  the listing;
* (none by default in the design: ``config="listing"`` uses ONESHOT's 0.30 s, its
  observer rule and its six-model search; ``config="robust"`` is the alternative with the
  text's 0.25 s, the observer search and model 2 only -- :mod:`tuken.strategies.config`);
* the speed-reference change ``DE`` switches to the new second in the period the speed
  reference is sent (the listing tests the second counter ``j`` instead of the period
  counter ``jj``, ``if(j.lt.(6+kdel))``, which only matters in the first seconds and is
  taken to be a slip: ENGINE has ``if(jj.lt.8)``).
"""
from __future__ import annotations

import numpy as np

from tuken.cell import Measurement

from .base import ONESHOT_LIMITS, Action, RSTLaw, Strategy, Timing, control_timing
from .config import configuration_summary, get_config, listing_observer

__all__ = ["OneShot", "OneShotDesign", "design_from_models", "identify_cell", "DEFAULT_MODELS", "ALL_MODELS"]

#: Model structures of the ``"robust"`` configuration: the second-order-plus-delay model 2
#: (Section 6.1's conclusion, Tables 6.1-6.4).  The listing's ``parest`` (the default
#: configuration) searches all six by SSE; on the physical simulated cell the SSE search picks
#: the three-pole models 4-6 in most seeds, with a delay traded for a pole (0.0-0.2 s
#: instead of 0.4 s) or a pole at s ~ 0 (DC gain 100x the measured one), and those
#: designs drive the loop to the actuator limits within seconds (finding S11).
DEFAULT_MODELS = (2,)
ALL_MODELS = (1, 2, 3, 4, 5, 6)

#: size of the identification steps (``IDENT``: ``iac1 = 100`` counts, 1300 -> 1200 rpm)
THROTTLE_STEP = 100.0
SPEED_STEP = 100.0


class OneShotDesign:
    """Everything the one-shot procedure designs from one pair of identified models.

    Attributes: ``gp``, ``gd`` (identified continuous models, ``Candidate``-like with
    ``num``, ``den``, ``delay_s``), ``fsample``, ``kdel``, ``h``, ``b``, ``a``
    (delay-free throttle model at ``h``), ``placement`` (``PolePlacementDesign``),
    ``ff`` (``FeedforwardDesign``), ``ff_num``/``ff_den`` (compensator with its extra
    delay folded in), ``problems`` (reasons the design is doubtful), ``R``, ``S``, ``T``.

    Parameters
    ----------
    gp, gd : Candidate-like
        The throttle-torque and speed-torque models (``num``, ``den`` continuous, descending
        powers of s, ``delay_s``).
    cancel_zeros : bool
        Cancel the plant zeros (Eq 5.16) or not (Eq 5.19).
    tau : float
        Desired closed-loop time constant (s).
    observer : float or str
        Observer rule of :func:`tuken.design.pole_placement` (``"listing"`` picks the
        listing's rule by model order).
    h : float, optional
        Control period (s); default from the ``KDEL``/``FSAMPLE`` table.
    kdel : int, optional
        Smith-predictor delay (periods); default from the table.
    integrator : bool
        Integral action in R.
    timing_table : str
        ``"extended"`` or ``"listing"`` (:func:`~tuken.strategies.base.control_timing`).
    """

    def __init__(self, gp, gd, *, cancel_zeros=False, tau=0.25, observer="search", h=None,
                 kdel=None, integrator=True, timing_table="extended"):
        from tuken.design import pole_placement
        from tuken.design.feedforward import feedforward
        from tuken.ident import discretize

        self.gp, self.gd = gp, gd
        self.problems: list[str] = []
        kp = int(round(gp.delay_s / 0.02))
        if h is None:
            fs, kd = control_timing(kp, timing_table)
            self.fsample, self.h = fs, 1.0 / fs
        else:
            self.h = float(h)
            self.fsample = int(round(1.0 / self.h))
            if abs(self.fsample * self.h - 1.0) > 1e-9:
                raise ValueError(f"control period {h} s does not divide one second")
            kd = int(round(gp.delay_s / self.h))
        self.kdel = int(kd if kdel is None else kdel)
        self.kp = kp
        dm = discretize(gp.num, gp.den, self.h)
        self.b, self.a = np.asarray(dm.num, float), np.asarray(dm.den, float)
        self.tau = float(tau)
        #: the observer rule asked for ("listing": by plant order, see listing_observer)
        self.observer_rule = observer
        if isinstance(observer, str) and observer == "listing":
            observer = listing_observer(len(self.a) - 1, bool(cancel_zeros))
        self.observer = observer
        self.placement = pole_placement(self.b, self.a, self.h, tau=tau, integrator=integrator,
                                        cancel_zeros=cancel_zeros, observer=observer)
        if not self.placement.implementable:
            self.problems.extend(self.placement.report.reasons)
        self.R, self.S, self.T = self.placement.R, self.placement.S, self.placement.T
        self.ff = feedforward((gp.num, gp.den), (gd.num, gd.den), self.h,
                              delay_p=gp.delay_s, delay_d=gd.delay_s)
        num, den = np.asarray(self.ff.num, float), np.asarray(self.ff.den, float)
        if self.ff.delay:
            den = np.concatenate([den, np.zeros(self.ff.delay)])
        if not self.ff.stable:
            self.problems.append("feedforward compensator unstable: not applied")
            num, den = np.zeros(1), np.ones(1)
        self.ff_num, self.ff_den = num, den

    def summary(self) -> dict:
        """Returns
        -------
        dict
            The models, timing, discrete model, R, S, T, observer, feedforward and problems,
            JSON-ready.
        """
        def tf(c):
            return {"model": int(getattr(c, "model", 0)), "num": [float(v) for v in c.num],
                    "den": [float(v) for v in c.den], "delay_s": float(c.delay_s)}
        return {
            "throttle_model": tf(self.gp), "speed_model": tf(self.gd),
            "kp": self.kp, "fsample_hz": self.fsample, "kdel": self.kdel, "h_s": self.h,
            "b_z": self.b.tolist(), "a_z": self.a.tolist(),
            "R": np.asarray(self.R).tolist(), "S": np.asarray(self.S).tolist(),
            "T": np.asarray(self.T).tolist(), "a_o": float(self.placement.a_o),
            "tau_s": self.tau, "observer_rule": self.observer_rule if isinstance(self.observer_rule, str)
            else float(self.observer_rule),
            "observer": self.observer if isinstance(self.observer, str) else float(self.observer),
            "feedforward": {"num": self.ff_num.tolist(), "den": self.ff_den.tolist(),
                            "kind": self.ff.kind},
            "problems": list(self.problems),
        }


def design_from_models(gp, gd, **kw) -> OneShotDesign:
    """:class:`OneShotDesign` from two identified models (any objects with ``num``,
    ``den`` (continuous, descending powers of s) and ``delay_s``).

    Parameters
    ----------
    gp, gd : Candidate-like
        Throttle-torque and speed-torque models.
    **kw
        Keywords of :class:`OneShotDesign`.

    Returns
    -------
    OneShotDesign
    """
    return OneShotDesign(gp, gd, **kw)


def identify_cell(cell, *, speed_rpm=None, models=None, method=None, config="listing", **ident_options):
    """Both step tests of ``IDENT`` on ``cell`` and the structure/delay search of ``parest``.

    Returns ``(gp, gd, records)`` -- the selected throttle-torque and speed-torque
    candidates (``tuken.ident.Candidate``) and the two ``StepIdentification`` results.
    Raises RuntimeError if no admissible model is found (the run reports it as a failed
    preparation).

    Parameters
    ----------
    cell : tuken.cell.Cell
        Runs the step tests (``step_tests``).
    speed_rpm : float, optional
        Base speed of the tests (default idle).
    models : sequence of int, optional
        Candidate structures (Tables 6.1-6.4); default the configuration's.
    method : str, optional
        Estimator of :func:`tuken.ident.identify_step`; default the configuration's
        (``"pmf-1991"`` for the listing's).
    config : str or StrategyConfig
        The configuration that gives ``models``, ``method`` and the identification options
        not given (default ``"listing"``).
    **ident_options
        More keywords of :func:`tuken.ident.identify_step`.
    """
    from tuken.ident import identify_step

    cfg = get_config(config)
    _, models, _ = cfg.resolve(models=models)
    method, ident_options = cfg.identification(method, ident_options)

    rec_p, rec_d = cell.step_tests(THROTTLE_STEP, SPEED_STEP, speed_rpm=speed_rpm)
    idp = identify_step(rec_p.y, THROTTLE_STEP, step_index=rec_p.step_index, h=rec_p.h,
                        models=models, method=method, **ident_options)
    idd = identify_step(rec_d.y, SPEED_STEP, step_index=rec_d.step_index, h=rec_d.h,
                        models=models, method=method, **ident_options)
    if idp.best is None:
        raise RuntimeError("throttle-torque identification found no admissible model")
    if idd.best is None:
        raise RuntimeError("speed-torque identification found no admissible model")
    return idp.best, idd.best, (idp, idd)


class _FixedRSTStrategy(Strategy):
    """Shared run-time part of the one-shot and fixed strategies: one RST law."""

    design: OneShotDesign

    def __init__(self, antiwindup=True):
        super().__init__()
        self.antiwindup = antiwindup
        self.law: RSTLaw | None = None

    def _set_timing(self, d: OneShotDesign):
        self.timing = Timing(periods_per_second=d.fsample, reads_per_period=1,
                             speed_output_period=min(d.kdel, d.fsample - 1), delay_periods=d.kdel)

    def begin(self, torque0: float, speed0: float) -> None:
        d = self.design
        self.law = RSTLaw(d.R, d.S, d.T, d.b, d.a, d.kdel, d.ff_num, d.ff_den,
                          offset=torque0, antiwindup=self.antiwindup)

    def control(self, sample: Measurement, r: float, de: float, u_prev: float) -> Action:
        blo, bhi = self.limits.bounds(sample.position_v, u_prev, self.c_start)
        u, uu, yhat, em = self.law.step(r, sample.torque_ftlb, de, (blo, bhi))
        return Action(u=u, u_unlimited=uu, params={"y_hat": yhat, "e_m": em},
                      fallback=self.lost_commands(sample, u_prev))


class OneShot(_FixedRSTStrategy):
    """One-shot self-tuning control (``PROGRAM ONESHOT``).

    Parameters
    ----------
    cancel_zeros : bool
        Cancel the process zeros in the pole placement (Table 6.6) or not (Table 6.5).
    config : ``"listing"`` (default) or ``"robust"``
        The named configuration (:mod:`tuken.strategies.config`) that gives ``tau``,
        ``observer``, ``models`` and the control-rate table when they are not given.
    tau : float, optional
        Desired closed-loop time constant (s): listing 0.30, robust 0.25 (Section 5.3.1).
    models : tuple, optional
        PMF structures searched: listing all six (:data:`ALL_MODELS`), robust
        :data:`DEFAULT_MODELS` (model 2), see finding S11.
    observer : optional
        ``"listing"`` (by plant order, :func:`~tuken.strategies.config.listing_observer`),
        ``"search"``, ``"pole"`` or a fixed a_o.
    method : str, optional
        Estimator of :func:`tuken.ident.identify_step`; default the configuration's
        (listing ``"pmf-1991"``, robust ``"pmf"``).  Another value is a modification of the
        configuration, reported in ``describe()["config"]["modified"]``.
    antiwindup : bool
        Section 5.6's anti-reset windup (True) or the listing's loop (False).
    ident_options : dict
        Further keywords of ``identify_step`` (e.g. ``refine_delay=False``).
    fsample : int, optional
        Control rate (Hz) instead of the listing's ``KDEL``/``FSAMPLE`` table; the Smith
        delay is then the identified delay rounded to whole periods.  The listing's table
        gives 4 Hz for an identified delay of 0.46-0.50 s, and the speed reference and the
        recorded feedback move to 0.5 s into each second (finding S18).
    """

    limits = ONESHOT_LIMITS

    def __init__(self, cancel_zeros: bool = False, tau: float | None = None, models=None,
                 method: str | None = None, antiwindup: bool = True, observer=None,
                 ident_options: dict | None = None, fsample: int | None = None, config="listing"):
        super().__init__(antiwindup)
        cfg = get_config(config)
        self.config = cfg
        tau, models, observer = cfg.resolve(tau, models, observer)
        method, ident_options = cfg.identification(method, ident_options)
        if fsample is not None and (int(fsample) != fsample or not 1 <= int(fsample) <= 50):
            raise ValueError(f"fsample must be a whole number of Hz in 1..50, got {fsample!r}")
        self.fsample = None if fsample is None else int(fsample)
        self.ident_options = ident_options
        if tau <= 0:
            raise ValueError("tau must be a positive time constant (s)")
        self.cancel_zeros = bool(cancel_zeros)
        self.name = "one-shot-cancel" if cancel_zeros else "one-shot"
        self.tau, self.models, self.method, self.observer = float(tau), tuple(models), method, observer

    def prepare(self, cell, rng=None) -> None:
        """Parameters
        ----------
        cell : tuken.cell.Cell
            The test cell.
        rng : numpy.random.Generator, optional
            Unused (the preparation is deterministic given the cell).
        """
        gp, gd, _ = identify_cell(cell, models=self.models, method=self.method, config=self.config,
                                  **self.ident_options)
        self.design = OneShotDesign(gp, gd, cancel_zeros=self.cancel_zeros, tau=self.tau,
                                    observer=self.observer, timing_table=self.config.timing,
                                    h=None if self.fsample is None else 1.0 / self.fsample)
        self._set_timing(self.design)
        self.info = {"config": self.config.as_run(tau=self.tau, models=self.models, observer=self.observer,
                                                  estimator=self.method, ident_options=self.ident_options),
                     "estimator": self.method, "design": self.design.summary()}
        self.prepared = True

    def configuration(self) -> dict:
        """The named configuration as this strategy runs it (see :meth:`Strategy.configuration`).

        Returns
        -------
        dict
        """
        d = configuration_summary(self.config, tau=self.tau, models=self.models, observer=self.observer,
                                  estimator=self.method, ident_options=self.ident_options)
        d["procedure"] = "PROGRAM ONESHOT (IDENT, parest, design, the cycle)"
        return d
