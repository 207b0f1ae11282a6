"""Samples a controller did not receive: bridged, so its state never jumps.

A controller's discrete filters take one step per sample (the motor PD's velocity is
``(theta_m[k] - theta_m[k-1]) / dt``, the outer loops are discretized at ``dt``).  On the
ROS graph a node that falls behind reads only the newest of its inputs (keep-last): the
samples in between never reach it.  Stepping once across a gap of n samples would take the
n-sample change of the encoder for a one-sample one: the velocity n times too large and a
kick of the command (1.95 V and -2 V after gaps of 78 and 144 samples at rest, measured on a
graph starved of CPU, which moved the arm 19 mrad without a goal).

:class:`GapBridge` feeds the controller the missing samples first, the measurement and the
reference interpolated linearly between the last sample it took and the new one (their
commands are not used: nothing could apply them), then the new sample.  For inputs linear
in time the bridged samples are the missing ones and the command is the one of the
complete sequence; otherwise the state follows the average slope over the gap, as a
sensor sampled more slowly would.  A gap longer than ``max_gap`` samples is not guessed
across: the controller's state starts afresh at the new sample (as after a reset).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from flexarm_core.control.base import Controller, Measurement
from flexarm_core.validate import non_negative_int, positive

Array = NDArray[np.float64]

MAX_GAP = 100
"""Samples (0.2 s at 2 ms) bridged at most; a longer gap restarts the controller's state."""


class GapBridge:
    """A controller's samples made contiguous (see the module docstring).

    Parameters
    ----------
    dt : float
        Sample time (s).
    max_gap : int
        Longest gap (samples) bridged; a longer one restarts the controller's state.

    Attributes
    ----------
    bridged : int
        Samples fed by interpolation so far.
    restarts : int
        Gaps longer than ``max_gap`` (controller state restarted).
    """

    def __init__(self, dt: float, max_gap: int = MAX_GAP) -> None:
        self.dt = positive(dt, 'sample_time')
        self.max_gap = non_negative_int(max_gap, 'max_gap')
        self.bridged = 0
        self.restarts = 0
        self._last: tuple[float, Measurement, Array] | None = None

    def reset(self) -> None:
        """Forget the last sample (a new run: the controller's state was reset too)."""
        self._last = None

    def gap(self, t: float) -> int:
        """Samples from the last one taken to time ``t`` (s); 1 when contiguous or first."""
        if self._last is None:
            return 1
        return int(round((t - self._last[0]) / self.dt))

    def command(self, ctrl: Controller, meas: Measurement, ref: Array) -> Array:
        """``ctrl.command(meas, ref)`` after the samples missing since the last call.

        Parameters
        ----------
        ctrl : Controller
            The controller (its ``batch`` state of shape (B,)).
        meas : Measurement
            The new sample; ``theta_m``, ``g_coup`` of shape (B,).
        ref : ndarray, shape (5,) or (B, 5)
            Reference position..snap at ``meas.t``.

        Returns
        -------
        ndarray, shape (B,)
            Motor command (V).
        """
        ref = np.asarray(ref, dtype=float)
        n = self.gap(meas.t)
        if n > self.max_gap:
            ctrl.reset(ctrl.batch)
            self.restarts += 1
        elif n > 1 and self._last is not None:
            t0, m0, r0 = self._last
            for i in range(1, n):
                f = i / n
                mi = Measurement(t=t0 + i * self.dt,
                                 theta_m=m0.theta_m + f * (meas.theta_m - m0.theta_m),
                                 g_coup=m0.g_coup + f * (meas.g_coup - m0.g_coup))
                ctrl.command(mi, r0 + f * (ref - r0))
            self.bridged += n - 1
        self._last = (float(meas.t), meas, ref)
        return ctrl.command(meas, ref)

    def counts(self) -> dict[str, Any]:
        """``bridged`` and ``restarts`` for a report."""
        return {'samples bridged': self.bridged, 'gaps restarted': self.restarts}
