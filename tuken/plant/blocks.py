"""The blocks of Fig 3.2 as precomputed discrete-time updates at a fixed base rate.

Every block keeps its state in plain Python floats and advances by one base period
``dt`` (0.02 s, the 50 Hz rate of the identification tests) per call, with
coefficients computed once at construction (exact zero-order-hold discretisation of
the linear parts, ``scipy.linalg.expm``).  There is no ODE solver call per sample.

Blocks (Chapter 3, Fig 3.2):

* :class:`StepMotorActuator` -- Section 3.1 and the listings' COM1 protocol: position in
  steps, relative step commands, microprocessor latency, travel limits (limit switches),
  slew moves (``M+5``/``M-5``), position-sensor voltage (490.2 steps per volt).
* :class:`Governor` -- Eqs 3.1-3.4, mechanical-hydraulic governor with the speed-squared
  flyweight force, the transfer-pump pressure force and a flyweight radius that grows
  with the valve travel (so the effective stiffness falls with speed).
* :class:`FiringDelay` -- Eq 3.5 variable transport delay.
* :class:`Combustion` -- Eq 3.6 with the engine's full-load (maximum-torque) curve and a
  lightly turbocharged part of the torque that lags the fuel.
* :class:`InertiaDyno` -- Eqs 3.7-3.9: engine+dynamometer inertia and friction, and the GE
  Siltron speed controller as a black box (reference lag, PI, current-loop lag, torque
  and power limits).
* :class:`Prefilter` -- the selectable analog prefilter of the torque channel (Section
  5.6), with filtered white measurement noise sampled exactly.
* ADC and sensor calibrations of the listings (:func:`volts_to_counts` etc.).
"""
from __future__ import annotations

import math

import numpy as np

from tuken.cell import STEPS_PER_VOLT  # steps of the actuator per volt (``IMAX=(C-1.40)*490.2``)

from .actuator import StepMotorActuator  # noqa: F401  (re-exported)
from .converter import (  # noqa: F401  (re-exported)
    ADC_COUNTS,
    SPEED_GAIN_RPM_PER_V,
    SPEED_OFFSET_RPM,
    TORQUE_GAIN_FTLB_PER_V,
    TORQUE_OFFSET_FTLB,
    counts_to_volts,
    firing_delay_s,
    speed_from_reference_count,
    speed_from_volts,
    speed_reference_count,
    torque_from_volts,
    volts_from_speed,
    volts_from_torque,
    volts_to_counts,
    zoh,
)

__all__ = [
    "ADC_COUNTS", "counts_to_volts", "volts_to_counts", "speed_from_volts", "volts_from_speed",
    "torque_from_volts", "volts_from_torque", "speed_reference_count", "speed_from_reference_count",
    "STEPS_PER_VOLT", "firing_delay_s", "zoh", "StepMotorActuator", "Governor", "FiringDelay",
    "Combustion", "InertiaDyno", "Prefilter", "RPM_TO_RAD_S", "FTLB_TO_NM",
]

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
FTLB_TO_NM = 1.3558179483314004

# --------------------------------------------------------------------------------------
# 3.2 governor
# --------------------------------------------------------------------------------------
class Governor:
    """Mechanical-hydraulic governor, Eqs 3.1-3.4, advanced exactly per base period.

    Force balance on the metering valve, ``x`` measured from the full-fuel stop toward
    shut-off (m)::

        m_e x'' + beta x' + K x = m r(x) w_g^2 - K_l x_a - A K_t w_g + F_0      (3.1-3.3)
        r(x) = r_0 + lam x,      q = K_m (x_max - x)                             (3.4)

    ``w_g`` is the governor shaft speed (rad/s, ``gear`` times the engine speed), ``x_a``
    the throttle (speed-lever) position (in).  Eq 3.4 is printed as ``q = K_m x``; with
    the signs of Eq 3.1 that would make fuel *rise* with speed (no governing action), so
    ``x`` is read as travel toward shut-off (finding).  Because the flyweights swing out
    as the valve closes (``lam > 0``), the flyweight force contributes a negative
    stiffness ``m lam w_g^2``: the effective stiffness ``K - m lam w_g^2`` falls with
    speed, so the governor's gain rises and its response slows at high speed -- the
    physical reason this model gives the gain and delay trends of Tables 6.8-6.11.

    The speed-dependent linear part is discretised exactly on a speed grid (every
    ``grid_rpm``) at construction; ``update`` looks up the nearest grid point.
    The valve stops at ``0`` and ``x_max``.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    m_kg, r0_m, lam, gear, me_kg, beta_ns_m, k_n_m, kl_n_in, area_m2, kt_pa_s, f0_n, km_mm3_m, x_max_m : float
        The constants of Eqs 3.1-3.4 (units in the names; see :class:`~tuken.plant.PlantParameters`).
    grid_rpm, max_rpm : float
        The speed grid of the exact discretisation (rpm).
    """

    def __init__(self, dt: float, *, m_kg: float, r0_m: float, lam: float, gear: float, me_kg: float,
                 beta_ns_m: float, k_n_m: float, kl_n_in: float, area_m2: float, kt_pa_s: float,
                 f0_n: float, km_mm3_m: float, x_max_m: float, grid_rpm: float = 10.0, max_rpm: float = 3200.0):
        self.dt = float(dt)
        self.m, self.r0, self.lam, self.gear = m_kg, r0_m, lam, gear
        self.me, self.beta, self.k = me_kg, beta_ns_m, k_n_m
        self.kl, self.area, self.kt, self.f0 = kl_n_in, area_m2, kt_pa_s, f0_n
        self.km, self.x_max = km_mm3_m, x_max_m
        self.grid_rpm = float(grid_rpm)
        n = int(max_rpm / grid_rpm) + 2
        self.table = []
        for i in range(n):
            wg = gear * i * grid_rpm * RPM_TO_RAD_S
            keff = k_n_m - m_kg * lam * wg * wg
            A = [[0.0, 1.0], [-keff / me_kg, -beta_ns_m / me_kg]]
            Ad, Bd = zoh(A, [[0.0], [1.0 / me_kg]], dt)
            self.table.append((float(Ad[0, 0]), float(Ad[0, 1]), float(Ad[1, 0]), float(Ad[1, 1]),
                               float(Bd[0, 0]), float(Bd[1, 0])))
        self.x = x_max_m
        self.v = 0.0

    def force(self, rpm: float, x_a_in: float) -> float:
        """Right-hand side of Eq 3.1 without the ``lam x`` term (N).

        Parameters
        ----------
        rpm : float
            Engine speed.
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        wg = self.gear * rpm * RPM_TO_RAD_S
        return self.m * self.r0 * wg * wg - self.kl * x_a_in - self.area * self.kt * wg + self.f0

    def k_eff(self, rpm: float) -> float:
        """Effective stiffness ``K - m lam w_g^2`` (N/m) at an engine speed (rpm).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
        """
        wg = self.gear * rpm * RPM_TO_RAD_S
        return self.k - self.m * self.lam * wg * wg

    def static_x(self, rpm: float, x_a_in: float) -> float:
        """Steady valve position (m), clipped to the stops.

        Parameters
        ----------
        rpm : float
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        x = self.force(rpm, x_a_in) / self.k_eff(rpm)
        return 0.0 if x < 0.0 else (self.x_max if x > self.x_max else x)

    def fuel(self, x: float) -> float:
        """Eq 3.4 (read as travel toward shut-off): fuel per injection (mm^3/stroke).

        Parameters
        ----------
        x : float
            Valve position (m).

        Returns
        -------
        float
        """
        return self.km * (self.x_max - x)

    def update(self, rpm: float, x_a_in: float) -> float:
        """One base period with speed and lever held; returns the valve position (m).

        Parameters
        ----------
        rpm : float
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        i = int(rpm / self.grid_rpm + 0.5)
        if i < 0:
            i = 0
        elif i >= len(self.table):
            i = len(self.table) - 1
        a00, a01, a10, a11, b0, b1 = self.table[i]
        f = self.force(rpm, x_a_in)
        x, v = self.x, self.v
        x, v = a00 * x + a01 * v + b0 * f, a10 * x + a11 * v + b1 * f
        if x < 0.0:
            x, v = 0.0, 0.0 if v < 0.0 else v
        elif x > self.x_max:
            x, v = self.x_max, 0.0 if v > 0.0 else v
        self.x, self.v = x, v
        return x


# --------------------------------------------------------------------------------------
# 3.3 combustion
# --------------------------------------------------------------------------------------
class FiringDelay:
    """Variable transport delay of Eq 3.5 (ring buffer, linear interpolation).

    The delay is ``scale * T_f(w) + extra_s``; with ``scale = 1`` and ``extra_s = 0`` this
    is Eq 3.5 exactly.  ``extra_s`` is the injection-system lag (pump-to-nozzle fuel line
    and the angle between metering and injection).

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    extra_s : float
        Injection-system lag added to Eq 3.5 (s).
    scale : float
        Multiple of Eq 3.5.
    max_delay_s : float
        Length of the delay line (s).
    initial : float
        Initial content.
    """

    def __init__(self, dt: float, extra_s: float = 0.0, scale: float = 1.0, max_delay_s: float = 1.0,
                 initial: float = 0.0):
        self.dt = float(dt)
        self.extra_s = float(extra_s)
        self.scale = float(scale)
        self.n = int(max_delay_s / dt) + 3
        self.buf = [float(initial)] * self.n
        self.i = 0

    def delay_s(self, rpm: float) -> float:
        """The delay at a speed: ``scale * firing_delay_s(rpm) + extra_s``.

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
            Seconds.
        """
        return self.scale * firing_delay_s(rpm) + self.extra_s

    def reset(self, value: float) -> None:
        """Fill the delay line with one value (a steady state).

        Parameters
        ----------
        value : float
        """
        self.buf = [float(value)] * self.n

    def update(self, q: float, rpm: float) -> float:
        """Push the newest value, return the value ``delay_s(rpm)`` ago.

        Parameters
        ----------
        q : float
            Fuel per stroke now (mm^3).
        rpm : float
            Engine speed (sets the delay).

        Returns
        -------
        float
        """
        n = self.n
        self.i = (self.i + 1) % n
        buf = self.buf
        buf[self.i] = q
        d = (self.scale * firing_delay_s(rpm) + self.extra_s) / self.dt
        if d > n - 2:
            d = n - 2.0
        k = int(d)
        fr = d - k
        a = buf[(self.i - k) % n]
        b = buf[(self.i - k - 1) % n]
        return a + fr * (b - a)


class Combustion:
    """Eq 3.6 ``T_E = K_e q e^{-T_f s}`` with the full-load curve and a turbocharger lag.

    Indicated torque (ft-lb) from the delayed fuel ``q`` (mm^3/stroke): a share of the
    torque follows the fuel through a first-order boost lag of ``turbo_tau_s`` (the engine
    is "very lightly turbocharged", Section 6.6); without the turbocharger that share is
    absent and the full-load fuel is lower by ``na_full_load_factor``.

    The lagged share grows with the boost the turbocharger has built: it is
    ``turbo_fraction * min(1, z / boost_fuel_mm3)``, ``z`` the lagged fuel (the exhaust
    energy that drives the turbine follows the fuel) and ``boost_fuel_mm3`` the full-load
    fuel at rated speed.  Near idle and no load the turbine does not spin up, so the
    torque follows the fuel without the boost lag; at full load the share is the whole
    ``turbo_fraction``.  The steady torque is ``K_e q`` at every load either way.  With
    ``boost_fuel_mm3 = None`` the share is the constant ``turbo_fraction``.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    ke : float
        ``K_e`` of Eq 3.6 (ft-lb per mm^3/stroke).
    turbo_fraction : float
        Share of the torque behind the boost lag.
    turbo_tau_s : float
        Boost lag (s).
    turbocharged : bool
    boost_fuel_mm3 : float, optional
        Fuel per stroke at which the lagged share reaches ``turbo_fraction`` (None: constant share).
    """

    def __init__(self, dt: float, ke: float, turbo_fraction: float, turbo_tau_s: float, turbocharged: bool = True,
                 boost_fuel_mm3: float | None = None):
        self.ke = float(ke)
        self.turbocharged = bool(turbocharged)
        self.eps = float(turbo_fraction) if turbocharged else 0.0
        self.a = math.exp(-dt / turbo_tau_s) if turbo_tau_s > 0 else 0.0
        self.inv_qb = 0.0 if boost_fuel_mm3 is None else 1.0 / float(boost_fuel_mm3)
        self.z = 0.0

    def reset(self, q: float) -> None:
        """Steady state at a fuel per stroke.

        Parameters
        ----------
        q : float
            mm^3 per stroke.
        """
        self.z = float(q)

    def update(self, q: float) -> float:
        """Parameters
        ----------
        q : float
            Delayed fuel per stroke (mm^3).

        Returns
        -------
        float
            Indicated torque (ft-lb).
        """
        z = self.z
        e = self.eps
        if self.inv_qb:
            b = z * self.inv_qb
            e = e * (1.0 if b > 1.0 else (b if b > 0.0 else 0.0))
        te = self.ke * ((1.0 - e) * q + e * z)
        self.z = self.a * z + (1.0 - self.a) * q
        return te


# --------------------------------------------------------------------------------------
# 3.4-3.5 inertia, friction and the dynamometer speed controller
# --------------------------------------------------------------------------------------
class InertiaDyno:
    """Eqs 3.7-3.9: ``J dw/dt = T_E - T_L - T_F``, ``T_L = f(w_set, w)``, exact ZOH.

    States: speed ``w`` (rpm), controller integral ``I`` (ft-lb), load torque ``T_L``
    (ft-lb) and the controller's filtered reference ``w_r`` (rpm)::

        J' w'   = T_E - T_L - B w - T_F0            (3.8 plus a constant friction part)
        w_r'    = (w_set - w_r) / tau_r              (reference lag of the Siltron)
        I'      = K_i (w - w_r)
        T_L'    = (K_p (w - w_r) + I - T_L) / tau_c  (armature current loop)

    ``J' = J * 2pi/60`` converts slug-ft^2 to ft-lb per rpm/s.  The load torque is
    limited to the dynamometer's absorbing/motoring capability (torque and power, Table
    3.1); while limited, the integral is frozen (anti-windup).

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    inertia_slugft2, b_ftlb_rpm, tf0_ftlb : float
        Inertia and friction (Eqs 3.7-3.8).
    kp_ftlb_rpm, ki_ftlb_rpms, tau_c_s, tau_r_s : float
        The dynamometer controller (Eq 3.9).
    absorb_hp, motor_hp, max_torque_ftlb : float
        The dynamometer's limits (Table 3.1).
    """

    def __init__(self, dt: float, *, inertia_slugft2: float, b_ftlb_rpm: float, tf0_ftlb: float, kp_ftlb_rpm: float,
                 ki_ftlb_rpms: float, tau_c_s: float, tau_r_s: float, absorb_hp: float = 150.0,
                 motor_hp: float = 120.0, max_torque_ftlb: float = 450.0):
        self.dt = float(dt)
        self.J = inertia_slugft2 * RPM_TO_RAD_S
        self.B, self.tf0 = b_ftlb_rpm, tf0_ftlb
        self.kp, self.ki, self.tau_c, self.tau_r = kp_ftlb_rpm, ki_ftlb_rpms, tau_c_s, tau_r_s
        self.absorb_hp, self.motor_hp, self.max_torque = absorb_hp, motor_hp, max_torque_ftlb
        J = self.J
        A = np.array([[-self.B / J, 0.0, -1.0 / J, 0.0],
                      [ki_ftlb_rpms, 0.0, 0.0, -ki_ftlb_rpms],
                      [kp_ftlb_rpm / tau_c_s, 1.0 / tau_c_s, -1.0 / tau_c_s, -kp_ftlb_rpm / tau_c_s],
                      [0.0, 0.0, 0.0, -1.0 / tau_r_s]])
        B = np.array([[1.0 / J, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 1.0 / tau_r_s]])
        self.A, self.Bc = A, B
        Ad, Bd = zoh(A, B, dt)
        self.Ad = [[float(v) for v in row] for row in Ad]
        self.Bd = [[float(v) for v in row] for row in Bd]
        self.w = 0.0
        self.I = 0.0
        self.tl = 0.0
        self.wr = 0.0

    def friction(self, rpm: float) -> float:
        """Friction torque ``T_F = T_F0 + B w`` (ft-lb) for w > 0 (Eq 3.7).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
        """
        return self.tf0 + self.B * rpm

    def limits(self, rpm: float) -> tuple[float, float]:
        """(most negative, most positive) load torque the dynamometer can produce (ft-lb).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        (float, float)
        """
        w = max(abs(rpm), 300.0)
        lo = -min(self.max_torque, 5252.0 * self.motor_hp / w)
        hi = min(self.max_torque, 5252.0 * self.absorb_hp / w)
        return lo, hi

    def set_state(self, w: float, wr: float, tl: float) -> None:
        """Set the state: speed, reference speed and load torque (the controller's integral follows).

        Parameters
        ----------
        w, wr : float
            Speed and delayed reference speed (rpm).
        tl : float
            Load torque (ft-lb).
        """
        self.w, self.wr, self.tl = float(w), float(wr), float(tl)
        self.I = float(tl) - self.kp * (w - wr)

    def update(self, te: float, wset: float) -> None:
        """One base period (Eqs 3.7-3.9, exact ZOH), the load torque held within :meth:`limits`.

        Parameters
        ----------
        te : float
            Engine torque (ft-lb).
        wset : float
            Speed reference (rpm).
        """
        a, b = self.Ad, self.Bd
        w, I, tl, wr = self.w, self.I, self.tl, self.wr
        # constant friction part acts only while turning (no static motoring at rest)
        u0 = te - (self.tf0 if w > 1.0 else 0.0)
        nw = a[0][0] * w + a[0][1] * I + a[0][2] * tl + a[0][3] * wr + b[0][0] * u0 + b[0][1] * wset
        nI = a[1][0] * w + a[1][1] * I + a[1][2] * tl + a[1][3] * wr + b[1][0] * u0 + b[1][1] * wset
        ntl = a[2][0] * w + a[2][1] * I + a[2][2] * tl + a[2][3] * wr + b[2][0] * u0 + b[2][1] * wset
        nwr = a[3][0] * w + a[3][1] * I + a[3][2] * tl + a[3][3] * wr + b[3][0] * u0 + b[3][1] * wset
        lo, hi = self.limits(nw)
        if ntl > hi:
            ntl, nI = hi, I
        elif ntl < lo:
            ntl, nI = lo, I
        if nw < 0.0:
            nw = 0.0
        self.w, self.I, self.tl, self.wr = nw, nI, ntl, nwr


# --------------------------------------------------------------------------------------
# 5.6 torque prefilter and measurement noise
# --------------------------------------------------------------------------------------
class Prefilter:
    """First-order analog prefilter of bandwidth ``w_b`` (rad/s) with white sensor noise.

    The load cell signal plus white noise of one-sided density ``noise_density``
    (ft-lb/sqrt(Hz)) passes the filter; the filtered noise is an Ornstein-Uhlenbeck
    process whose samples are generated exactly (stationary std
    ``noise_density * sqrt(w_b/4)``), so wider filters pass more noise and aliasing is
    represented correctly.  The signal part is advanced by exact ZOH.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    bandwidth_rad_s : float
        ``w_b`` (rad/s), > 0.
    noise_density : float
        One-sided density of the sensor noise (ft-lb/sqrt(Hz)).

    Raises
    ------
    ValueError
        For a bandwidth that is not positive.
    """

    BANDWIDTHS = (1.45, 6.5, 200.0, 2000.0)

    def __init__(self, dt: float, bandwidth_rad_s: float, noise_density: float = 0.0):
        if not (bandwidth_rad_s > 0 and math.isfinite(bandwidth_rad_s)):
            raise ValueError(f"prefilter bandwidth must be positive rad/s, got {bandwidth_rad_s!r}")
        self.w = float(bandwidth_rad_s)
        self.a = math.exp(-self.w * dt)
        self.sigma = float(noise_density) * math.sqrt(self.w / 4.0)
        self.gn = self.sigma * math.sqrt(1.0 - self.a * self.a)
        self.y = 0.0
        self.n = 0.0

    def reset(self, value: float) -> None:
        """Steady state at a torque.

        Parameters
        ----------
        value : float
            ft-lb.
        """
        self.y = float(value)

    def update(self, x: float, white: float) -> float:
        """Advance one period with input ``x`` and one standard normal ``white``.

        Parameters
        ----------
        x : float
            Load torque (ft-lb).
        white : float
            One standard normal sample (the measurement noise).

        Returns
        -------
        float
            The prefiltered measurement (ft-lb).
        """
        self.y = self.a * self.y + (1.0 - self.a) * x
        self.n = self.a * self.n + self.gn * white
        return self.y + self.n
