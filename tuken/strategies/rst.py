"""The RST + Smith predictor + feedforward law of Fig 5.5 in plain floats (re-exported by
:mod:`tuken.strategies.base`)."""
from __future__ import annotations

import math

__all__ = ["RSTLaw"]


# --------------------------------------------------------------------------------------
# the RST + Smith + feedforward law in plain floats
# --------------------------------------------------------------------------------------
class RSTLaw:
    """``R u_fb = T (r - e_m) - S y_hat`` with Smith predictor and feedforward (Fig 5.5).

    The loop of ``PROGRAM ONESHOT`` (``Y1``, ``Y``, ``ER1``..``ER4``, ``CON1``, ``DIS``)
    written with the design's polynomials, in plain Python floats (this runs once per
    control period; numpy per sample would dominate the cycle time):

    * Smith model ``A y1 = B u_fb`` driven by the feedback part ``u_fb`` (``CON1``),
      ``y_hat = y1 + offset`` (``Y = Y1 + AVE``), mismatch ``e_m = y - y_hat(t-k)``
      (``ER1``);
    * RST law on ``w = r - e_m`` (``ER2``) and ``y_hat``: ``R u_fb = T w - S y_hat``
      (``ER3``/``ER4``/``CON1`` -- the listing filters ``S/T y_hat`` recursively, which
      is the same law when T is stable; FIR sums here have no such restriction);
    * feedforward ``C u_ff = D de`` on the speed-reference change ``de`` (``DIS``);
    * ``u = u_fb + u_ff``, limited; anti-reset windup per Section 5.6: when the
      limited output differs from the computed one, the feedback part is back-calculated
      from the applied value (``u_fb = u_applied - u_ff``) before it enters the R
      recursion and the Smith model, which stops the integrator (``(z-1)`` in R) from
      winding up.  ``antiwindup=False`` is the listing (the unlimited ``CON1`` is kept).

    The tuken.design ``RSTController`` implements the same law with numpy; this class is
    a small plain-float adapter with a ``set_coefficients`` that keeps the signal
    histories (bumpless coefficient changes for gain scheduling and the adaptive
    regulator: the next output continues from the stored past inputs and outputs).

    Parameters
    ----------
    R, S, T : sequence of float
        The controller polynomials.
    b, a : sequence of float
        The Smith model (delay-free throttle-torque model at the control period).
    delay : int
        Smith-predictor delay (control periods).
    ff_num, ff_den : sequence of float
        The feedforward compensator.
    offset : float
        Idle torque ``AVE`` added to the model output (ft-lb).
    antiwindup : bool
        Back-calculate the feedback part from the applied output (Section 5.6).
    incremental : bool
        Smith model and feedforward in velocity form (see the attribute's comment).
    """

    def __init__(self, R, S, T, b, a, delay: int, ff_num=(0.0,), ff_den=(1.0,),
                 offset: float = 0.0, antiwindup: bool = True, incremental: bool = False):
        self.antiwindup = bool(antiwindup)
        #: run the Smith model and the feedforward in velocity form (increments of their
        #: inputs through the current coefficients, outputs accumulated).  With fixed
        #: coefficients this is the same law; when the coefficients change with the
        #: operating point (gain scheduling) each band's *local* gains act on the *local*
        #: changes, instead of the current band's gain being applied to the whole
        #: deviation from the cycle start (``DS(J) = SPREF(J) - SPREF(1)``), which made
        #: the feedforward and the model output jump by hundreds of counts / ft-lb
        #: between bands (finding S12).  It is *not* what gain scheduling uses any more:
        #: accumulated through changing coefficients, the increments leave a residue that
        #: depends on the path the speed took (finding C10); ``GainScheduling`` feeds this
        #: law the static map of its interpolated gains instead, with fixed-form filters.
        self.incremental = bool(incremental)
        self.offset = float(offset)
        self.delay = int(delay)
        nh = 40
        self.h_w = [0.0] * nh      # w(t-i)
        # y_hat(t-i): the past predicted torque is the idle torque (the listing's
        # ``Y(1..5) = AVE``).  Starting it at 0 made the S part see a step of the whole
        # idle torque in the first period (a kick of S0*AVE counts -- +500 steps, the
        # wrong way, on the simulated cell where AVE is about 45 ft-lb).
        self.h_y = [self.offset] * nh
        self.h_u = [0.0] * nh      # u_fb(t-1-i)
        self.h_y1 = [0.0] * nh     # y1(t-1-i) delay-free model output (no offset)
        self.h_yh = [self.offset] * nh  # y_hat(t-1-i) with offset (for the mismatch)
        self.h_d = [0.0] * nh      # de(t-i)
        self.h_ff = [0.0] * nh     # u_ff(t-1-i)
        # velocity-form histories (incremental=True)
        self.h_du = [0.0] * nh     # u_fb(t-1-i) - u_fb(t-2-i)
        self.h_dy1 = [0.0] * nh    # y1(t-1-i) - y1(t-2-i)
        self.h_dd = [0.0] * nh     # de(t-i) - de(t-1-i)
        self.h_dff = [0.0] * nh    # u_ff(t-1-i) - u_ff(t-2-i)
        self.set_coefficients(R, S, T, b, a, delay, ff_num, ff_den)

    def set_coefficients(self, R, S, T, b=None, a=None, delay=None, ff_num=None, ff_den=None):
        """New controller coefficients, keeping the signal histories (bumpless: the next output
        continues from the stored past inputs and outputs).

        Parameters
        ----------
        R, S, T : sequence of float
            The RST polynomials (``deg S, deg T <= deg R``; R with a non-zero finite lead).
        b, a : sequence of float, optional
            Smith model ``b/a`` (strictly proper).
        delay : int, optional
            Smith-predictor delay (control periods).
        ff_num, ff_den : sequence of float, optional
            Feedforward compensator (proper).

        Raises
        ------
        ValueError
            For a zero or non-finite lead of R, a non-causal controller, an improper model.
        """
        R = [float(v) for v in R]
        r0 = R[0]
        if r0 == 0 or not all(math.isfinite(v) for v in R):
            raise ValueError("R must have a non-zero finite leading coefficient")
        n = len(R)
        S = [float(v) / r0 for v in S]
        T = [float(v) / r0 for v in T]
        if len(S) > n or len(T) > n:
            raise ValueError("non-causal controller: deg S or deg T exceeds deg R")
        self.r = [v / r0 for v in R[1:]]
        self.s = [0.0] * (n - len(S)) + S
        self.t = [0.0] * (n - len(T)) + T
        if b is not None:
            b = [float(v) for v in b]
            a = [float(v) for v in a]
            a0 = a[0]
            na = len(a) - 1
            if len(b) > na:
                raise ValueError("Smith model must be strictly proper")
            self.ma = [v / a0 for v in a[1:]]
            bb = [0.0] * (na + 1 - len(b)) + [v / a0 for v in b]
            self.mb = bb[1:]
        if delay is not None:
            self.delay = int(delay)
        if ff_num is not None:
            num = [float(v) for v in ff_num]
            den = [float(v) for v in ff_den]
            d0 = den[0]
            m = len(den)
            if len(num) > m:
                raise ValueError("feedforward compensator must be proper")
            self.fn = [0.0] * (m - len(num)) + [v / d0 for v in num]
            self.fd = [v / d0 for v in den[1:]]

    @staticmethod
    def _push(hist, v):
        hist.pop()
        hist.insert(0, v)

    def predict(self) -> float:
        """Delay-free model output at this period, from past inputs.

        Returns
        -------
        float
        """
        if self.incremental:
            dy = 0.0
            for i, c in enumerate(self.ma):
                dy -= c * self.h_dy1[i]
            for i, c in enumerate(self.mb):
                dy += c * self.h_du[i]
            return self.h_y1[0] + dy
        y1 = 0.0
        for i, c in enumerate(self.ma):
            y1 -= c * self.h_y1[i]
        for i, c in enumerate(self.mb):
            y1 += c * self.h_u[i]
        return y1

    def step(self, r: float, y: float, de: float, bounds=(-math.inf, math.inf),
             u_prev: float = 0.0):
        """One control period.

        Parameters
        ----------
        r : float
            Load-torque reference.
        y : float
            Measured load torque.
        de : float
            Speed-reference change since the cycle start (the feedforward's input).
        bounds : (float, float)
            Absolute limits on ``u`` for this period.
        u_prev : float
            Command sent so far (unused by the law; kept for the strategies' signature).

        Returns
        -------
        (float, float, float, float)
            ``(u_applied, u_unlimited, y_hat, e_m)``.
        """
        y1 = self.predict()
        yhat = y1 + self.offset
        ydel = yhat if self.delay == 0 else self.h_yh[self.delay - 1]
        em = y - ydel
        w = r - em
        self._push(self.h_w, w)
        self._push(self.h_y, yhat)
        v = 0.0
        for i, c in enumerate(self.t):
            v += c * self.h_w[i]
        for i, c in enumerate(self.s):
            v -= c * self.h_y[i]
        for i, c in enumerate(self.r):
            v -= c * self.h_u[i]
        ufb = v
        # feedforward
        if self.incremental:
            self._push(self.h_dd, de - self.h_d[0])
            self._push(self.h_d, de)
            duff = 0.0
            for i, c in enumerate(self.fn):
                duff += c * self.h_dd[i]
            for i, c in enumerate(self.fd):
                duff -= c * self.h_dff[i]
            self._push(self.h_dff, duff)
            uff = self.h_ff[0] + duff
        else:
            self._push(self.h_d, de)
            uff = 0.0
            for i, c in enumerate(self.fn):
                uff += c * self.h_d[i]
            for i, c in enumerate(self.fd):
                uff -= c * self.h_ff[i]
        self._push(self.h_ff, uff)
        total = ufb + uff
        lo, hi = bounds
        applied = min(max(total, lo), hi)
        if self.antiwindup and applied != total:
            ufb = applied - uff
        self._push(self.h_du, ufb - self.h_u[0])
        self._push(self.h_dy1, y1 - self.h_y1[0])
        self._push(self.h_u, ufb)
        self._push(self.h_y1, y1)
        self._push(self.h_yh, yhat)
        return applied, total, yhat, em

    def hold(self):
        """Repeat the last feedback and feedforward outputs (ENGINE's small-command hold)."""
        self.h_u[0] = self.h_u[1]
        self.h_ff[0] = self.h_ff[1]
        self.h_du[0] = 0.0
        self.h_dff[0] = 0.0
