"""Self-tuning gain-scheduling control (Sections 4.4.2, 6.2).

The one-shot procedure is repeated in each of the five speed bands 1200-1400,
1400-1600, ..., 2000-2200 rpm (step tests at the band centre), one controller is
designed per band, and during the cycle the controller parameters -- R, S, T, the
Smith-predictor model and the feedforward compensator -- are interpolated linearly in
the *measured* speed between the band centres ("a straight line-interpolation was
applied", Section 6.2) and changed bumplessly (signal histories kept, see
:class:`~tuken.strategies.base.RSTLaw`).

No gain-scheduling program is printed (Appendix C lists ONESHOT and ENGINE only): this is
ONESHOT's procedure -- ``IDENT``'s step tests, ``parest``'s search with the configuration's
estimator, ONESHOT's design -- run once per speed band, with the same named configuration
(:mod:`tuken.strategies.config`) as the one-shot strategy, and reported so
(``describe()["procedure"]``).

Choices the dissertation leaves open (its gain-scheduling program is not listed):

* one control period for the whole run: chosen from the *median* of the five
  throttle delays with the ONESHOT table; each band's Smith delay is its own delay
  rounded to that period, and the delay of the nearest band is used (an integer
  cannot be interpolated);
* bands whose models differ in order are interpolated by writing the lower-order
  polynomials with the same degree (multiplying by a power of z, which leaves the law
  unchanged);
* below the first and above the last band centre the end bands' parameters are used;
* the feedforward is scheduled on the *speed reference*, as a static map plus unit-gain
  dynamics: the compensator's DC gain ``g_i`` (throttle counts per rpm) is interpolated
  linearly between the band centres, ``U(de) = integral of g from the cycle-start speed
  to the reference speed`` is the throttle the speed change needs in steady state, and
  the interpolated compensator scaled to unit DC gain shapes its transient
  (``C u_ff = D' U(de)``, ``D'(1) = C(1)``).  With one band this is the one-shot law
  exactly.  Applying the current band's compensator to the whole change since the cycle
  start multiplies the 1200-2100 rpm change by the top band's gain (finding S12); running
  it on increments with the current band's gains makes ``u_ff`` depend on the path the
  speed took (finding C10: on seed 6 it had drifted to -229 counts at idle by 378 s, the
  Smith model to +366 ft-lb, and the loop ran away at 385 s).  The map has neither
  defect: it is a function of the reference speed only.
"""
from __future__ import annotations

import math

import numpy as np

from tuken.cell import Measurement
from tuken.poly import dc_gain  # noqa: F401  (re-exported: the gains of the feedforward map)

from .base import ONESHOT_LIMITS, Action, RSTLaw, Strategy, Timing, control_timing, interp_poly_sets
from .config import configuration_summary, get_config
from .oneshot import SPEED_STEP, OneShotDesign, identify_cell

__all__ = ["GainScheduling", "BANDS_RPM", "ff_gain_at", "feedforward_map_table", "dc_gain"]

BANDS_RPM = ((1200.0, 1400.0), (1400.0, 1600.0), (1600.0, 1800.0), (1800.0, 2000.0), (2000.0, 2200.0))


class GainScheduling(Strategy):
    """Gain-scheduled self-tuning control over five speed bands.

    Parameters: ``bands`` (rpm pairs), ``tau``, ``cancel_zeros``, ``models``, ``method``,
    ``antiwindup``, ``observer``, ``config`` (default ``"listing"``) as for
    :class:`~tuken.strategies.OneShot`; ``interpolate``: linear
    interpolation (True, Section 6.2) or switching to the band the speed is in (False,
    the "abrupt parameter changes" the text avoided).
    """

    name = "gain-scheduling"
    limits = ONESHOT_LIMITS

    def __init__(self, bands=BANDS_RPM, tau: float | None = None, cancel_zeros: bool = False,
                 models=None, method: str | None = None, antiwindup: bool = True,
                 interpolate: bool = True, ident_options: dict | None = None, observer=None,
                 config="listing"):
        super().__init__()
        cfg = get_config(config)
        self.config = cfg
        tau, models, observer = cfg.resolve(tau, models, observer)
        method, ident_options = cfg.identification(method, ident_options)
        self.observer = observer
        self.ident_options = ident_options
        bands = tuple((float(a), float(b)) for a, b in bands)
        if not bands or any(b <= a for a, b in bands):
            raise ValueError("bands must be (low, high) rpm pairs with high > low")
        self.bands = bands
        self.centres = np.array([(a + b) / 2 for a, b in bands])
        self.tau, self.cancel_zeros = float(tau), bool(cancel_zeros)
        self.models, self.method, self.antiwindup = tuple(models), method, bool(antiwindup)
        self.interpolate = bool(interpolate)
        self.designs: list[OneShotDesign] = []

    def prepare(self, cell, rng=None) -> None:
        """Parameters
        ----------
        cell : tuken.cell.Cell
            The test cell.
        rng : numpy.random.Generator, optional
            Unused (the preparation is deterministic given the cell).
        """
        ident = []
        for c in self.centres:
            # step_tests' speed_rpm is IDENT's base speed: the throttle test runs 100 rpm above it
            # and the speed step comes down to it.  Centre the throttle test on the band, as IDENT
            # does at idle (base 1200, test at 1300 rpm); passing the centre itself ran every
            # band's throttle test 100 rpm high (finding C8).
            gp, gd, _ = identify_cell(cell, speed_rpm=float(c) - SPEED_STEP, models=self.models,
                                      method=self.method, config=self.config, **self.ident_options)
            ident.append((gp, gd))
        kps = [int(round(gp.delay_s / 0.02)) for gp, _ in ident]
        fs, kdel = control_timing(int(np.median(kps)), self.config.timing)
        h = 1.0 / fs
        self.designs = [OneShotDesign(gp, gd, cancel_zeros=self.cancel_zeros, tau=self.tau, h=h,
                                      kdel=int(round(gp.delay_s / h)), observer=self.observer)
                        for gp, gd in ident]
        self.kdel = kdel
        self.timing = Timing(periods_per_second=fs, reads_per_period=1,
                             speed_output_period=min(kdel, fs - 1), delay_periods=kdel)
        self._sets = [(d.R, d.S, d.T, d.b, d.a, d.ff_num, d.ff_den) for d in self.designs]
        #: DC gain of each band's feedforward compensator (counts per rpm)
        self.ff_gains = np.array([dc_gain(d.ff_num, d.ff_den) for d in self.designs])
        self.info = {"config": self.config.as_run(tau=self.tau, models=self.models, observer=self.observer,
                                                  estimator=self.method, ident_options=self.ident_options),
                     "estimator": self.method,
                     "procedure": "no gain-scheduling program is printed: ONESHOT's procedure (IDENT, "
                                  "parest, design) per speed band, interpolated in the measured speed",
                     "bands_rpm": [list(b) for b in self.bands],
                     "designs": [d.summary() for d in self.designs]}
        self.prepared = True

    def configuration(self) -> dict:
        """The named configuration as this strategy runs it (see :meth:`Strategy.configuration`).

        Returns
        -------
        dict
        """
        d = configuration_summary(self.config, tau=self.tau, models=self.models, observer=self.observer,
                                  estimator=self.method, ident_options=self.ident_options)
        d["procedure"] = ("no gain-scheduling program is printed: ONESHOT's procedure (IDENT, parest, "
                          "design) per speed band, interpolated in the measured speed (Section 6.2)")
        return d

    def _params_at(self, speed):
        if self.interpolate:
            R, S, T, b, a, fn, fd = interp_poly_sets(self._sets, self.centres, speed)
        else:
            i = int(np.argmin(np.abs(self.centres - speed)))
            R, S, T, b, a, fn, fd = self._sets[i]
        # unit DC gain: the static part of the feedforward comes from the map U(de)
        g = dc_gain(fn, fd)
        fn = np.asarray(fn, float) / g if abs(g) > 1e-9 else np.zeros(1)
        return R, S, T, b, a, fn, fd

    def _delay_at(self, speed):
        i = int(np.argmin(np.abs(self.centres - speed)))
        return self.designs[i].kdel

    def ff_gain_at(self, speed_rpm):
        """Feedforward DC gain (counts/rpm) at a speed: linear between the band centres,
        constant outside them (the nearest band's, without ``interpolate``).

        Parameters
        ----------
        speed_rpm : float or array_like

        Returns
        -------
        numpy.ndarray
        """
        return ff_gain_at(speed_rpm, self.centres, self.ff_gains, self.interpolate)

    def feedforward_map(self, de_rpm):
        """Steady-state feedforward ``U(de)`` (counts) for a speed-reference change ``de``
        (rpm) from the cycle-start speed: the integral of :meth:`ff_gain_at`.

        Parameters
        ----------
        de_rpm : float or array_like

        Returns
        -------
        numpy.ndarray
        """
        return np.interp(de_rpm, self._map_de, self._map_u)

    def _build_map(self, speed0: float) -> None:
        de, u = feedforward_map_table(self.centres, self.ff_gains, speed0, self.interpolate)
        self._map_de, self._map_u = de, u
        self._map_list = (de[0], de.tolist(), u.tolist())

    def _map(self, de: float) -> float:
        x0, xs, us = self._map_list
        k = int(de - x0)
        if k < 0:
            return us[0]
        if k >= len(xs) - 1:
            return us[-1]
        return us[k] + (de - xs[k]) * (us[k + 1] - us[k])

    def begin(self, torque0: float, speed0: float) -> None:
        """Parameters
        ----------
        torque0 : float
            The averaged idle torque (``AVE``, ft-lb).
        speed0 : float
            Idle speed (rpm).
        """
        self._build_map(float(speed0))
        R, S, T, b, a, fn, fd = self._params_at(speed0)
        self.law = RSTLaw(R, S, T, b, a, self._delay_at(speed0), fn, fd, offset=torque0,
                          antiwindup=self.antiwindup)
        self._last_speed = None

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
        sp = sample.speed_rpm
        if self._last_speed is None or abs(sp - self._last_speed) > 0.5:
            R, S, T, b, a, fn, fd = self._params_at(sp)
            self.law.set_coefficients(R, S, T, b, a, self._delay_at(sp), fn, fd)
            self._last_speed = sp
        blo, bhi = self.limits.bounds(sample.position_v, u_prev, self.c_start)
        u, uu, yhat, em = self.law.step(r, sample.torque_ftlb, self._map(de), (blo, bhi))
        params = {"y_hat": yhat, "e_m": em, "S0": self.law.s[0], "T0": self.law.t[0],
                  "R1": self.law.r[0], "u_ff": self.law.h_ff[0]}
        return Action(u=u, u_unlimited=uu, params=params, fallback=self.lost_commands(sample, u_prev))


def ff_gain_at(speed_rpm, centres, gains, interpolate: bool = True):
    """Scheduled feedforward DC gain (counts/rpm) at ``speed_rpm``: linear in speed between
    the band ``centres`` (rpm), the end bands' gains outside them; with ``interpolate=False``
    the gain of the nearest band.

    Parameters
    ----------
    speed_rpm : float or array_like
    centres : array_like
        Band centre speeds (rpm).
    gains : array_like
        One feedforward DC gain per band (counts/rpm).
    interpolate : bool

    Returns
    -------
    numpy.ndarray
    """
    x = np.asarray(speed_rpm, float)
    centres, gains = np.asarray(centres, float), np.asarray(gains, float)
    if interpolate or len(centres) == 1:
        return np.interp(x, centres, gains)
    i = np.argmin(np.abs(np.subtract.outer(x, centres)), axis=-1)
    return gains[i]


def feedforward_map_table(centres, gains, speed0: float, interpolate: bool = True):
    """The scheduled feedforward map on a 1-rpm grid: ``(de, U)`` with
    ``U(de) = integral of ff_gain_at from speed0 to speed0 + de`` (counts), ``U(0) = 0``,
    over every reachable speed (600-3000 rpm; trapezoidal rule).

    Parameters
    ----------
    centres, gains : array_like
        As for :func:`ff_gain_at`.
    speed0 : float
        Cycle-start speed (rpm).
    interpolate : bool

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``de`` (rpm) and ``U`` (counts).
    """
    lo = min(0.0, 600.0 - speed0)
    hi = 3000.0 - speed0
    de = np.arange(math.floor(lo), math.ceil(hi) + 1.0)
    g = ff_gain_at(speed0 + de, centres, gains, interpolate)
    u = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(de))])
    u -= np.interp(0.0, de, u)
    return de, u
