"""Smith predictor (Section 5.4, Figs 5.4-5.5) as the listing ONESHOT runs it.

The predictor keeps a delay-free model ``B/A`` of the plant driven by the feedback
part of the control signal (``Y1`` driven by ``CON1`` in ONESHOT), and compares the
measured output with the model output delayed by ``k`` samples:

    y_hat(t)   = B/A u_fb(t)                       (Y1, plus the operating offset AVE)
    e_m(t)     = y(t) - y_hat(t - k)               (ER1 = B(JJ) - Y(JJ-KDEL))

With a perfect model ``e_m`` is zero (or the unmeasured disturbance), and the
controller acts on the predicted, delay-free output. ``k`` must be an integer number
of samples (Section 5.6: "the ratio of the sampling time to time delay should be an
integer"); ONESHOT chooses ``h`` from the estimated delay for that reason.
"""
from __future__ import annotations

import numpy as np

from tuken.design._discrete import plant_polynomials
from tuken.poly import as_poly

__all__ = ["SmithPredictor"]

_HIST = 32


class SmithPredictor:
    """Delay-free plant model plus delay line (Fig. 5.4).

    Parameters
    ----------
    b, a : array_like
        Delay-free discrete model ``B(z)/A(z)`` (descending, ``deg b < deg a``).
    delay : int
        Model delay ``k`` in samples (>= 0).
    offset : float
        Operating-point offset added to the model output (``AVE`` in the listing).

    Examples
    --------
    >>> sp = SmithPredictor([0.5], [1.0, -0.5], delay=2)
    >>> out = []
    >>> for _ in range(5):                  # unit feedback input from t = 0
    ...     yhat = sp.predict()
    ...     out.append((round(yhat, 4), round(sp.delayed(), 4)))
    ...     sp.update(1.0)
    >>> out                                 # (delay-free model, the same 2 samples late)
    [(0.0, 0.0), (0.5, 0.0), (0.75, 0.0), (0.875, 0.5), (0.9375, 0.75)]
    """

    def __init__(self, b, a, delay: int = 0, offset: float = 0.0):
        self._set_model(b, a)
        if int(delay) != delay or delay < 0:
            raise ValueError(f"delay must be a non-negative integer number of samples, got {delay}")
        if delay >= _HIST - 1:
            raise ValueError(f"delay {delay} too long (max {_HIST - 2} samples)")
        self.delay = int(delay)
        self.offset = float(offset)
        self.reset()

    @classmethod
    def from_tf(cls, plant, h: float | None = None, offset: float = 0.0) -> SmithPredictor:
        """Predictor for a python-control plant: discrete, or continuous sampled by the ZOH at
        ``h`` with its ``delay_s`` attribute split into whole samples (the delay line) and a
        fraction (kept in the model), see :func:`tuken.design.plant_polynomials`.

        Examples
        --------
        >>> import control
        >>> g = control.tf([800.0], [1.0, 4.0, 400.0])
        >>> g.delay_s = 0.7
        >>> sp = SmithPredictor.from_tf(g, h=0.05)
        >>> sp.delay, len(sp.a) - 1
        (14, 2)
        """
        b, a, _, d = plant_polynomials(plant, h)
        return cls(b, a, d, offset)

    def _set_model(self, b, a):
        b = as_poly(b, "b")
        a = as_poly(a, "a")
        if a[0] == 0:
            raise ValueError("a has a zero leading coefficient")
        b, a = b / a[0], a / a[0]
        if len(b) >= len(a):
            raise ValueError("Smith predictor model must be strictly proper (deg b < deg a)")
        n = len(a) - 1
        if n >= _HIST - 1:
            raise ValueError("model order too high")
        self.b = b
        self.a = a
        # y_hat(t) = -sum_{i>=1} a_i y_hat(t-i) + sum_{i>=1} bb_i u(t-i), bb padded
        self._a = a[1:]
        self._b = np.pad(b, (n - len(b) + 1, 0))[1:]

    def reset(self):
        """Zero the model state (output and input histories)."""
        self._yh = np.zeros(_HIST)   # _yh[i] = y_hat(t-1-i) (delay-free, no offset)
        self._u = np.zeros(_HIST)    # _u[i] = u_fb(t-1-i)
        self._cur = 0.0

    def set_model(self, b, a, delay: int | None = None):
        """Replace the model keeping the signal histories (bumpless continuation)."""
        self._set_model(b, a)
        if delay is not None:
            if int(delay) != delay or delay < 0 or delay >= _HIST - 1:
                raise ValueError(f"bad delay {delay}")
            self.delay = int(delay)

    def predict(self) -> float:
        """Delay-free model output at the current sample (from past inputs only)."""
        na = len(self._a)
        self._cur = float(-self._a @ self._yh[:na] + self._b @ self._u[:na])
        return self._cur + self.offset

    def delayed(self) -> float:
        """Model output ``k`` samples ago (``y_hat(t-k)``, with offset)."""
        if self.delay == 0:
            return self._cur + self.offset
        return float(self._yh[self.delay - 1]) + self.offset

    def mismatch(self, y: float) -> float:
        """``e_m = y - y_hat(t-k)`` (call after :meth:`predict`)."""
        return float(y) - self.delayed()

    def update(self, u_fb: float):
        """Shift in the current prediction and the applied feedback input ``u_fb(t)``."""
        self._yh = np.roll(self._yh, 1)
        self._yh[0] = self._cur
        self._u = np.roll(self._u, 1)
        self._u[0] = float(u_fb)
