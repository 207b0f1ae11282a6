"""Command safety of the plant and the hardware bridge (not of the controllers).

:class:`CommandGuard` turns a requested motor command into the applied one: non-finite
commands and missing ones (watchdog) become 0 V and are counted, the rest is saturated to
+-v_max; while more than one node publishes commands, 0 V is applied.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.validate import non_negative_int, positive


def safe_command(v: ArrayLike, v_max: float) -> NDArray[np.float64]:
    """Batched plant-side rule: non-finite -> 0 V, the rest saturated to +-v_max."""
    arr = np.asarray(v, dtype=float)
    return np.clip(np.where(np.isfinite(arr), arr, 0.0), -v_max, v_max)


class CommandGuard:
    """Saturation, NaN/inf rejection, watchdog and multiple-publisher refusal."""

    def __init__(self, v_max: float) -> None:
        self.v_max = positive(v_max, 'v_max')
        self.non_finite = 0
        self.saturated = 0
        self.watchdog = 0
        self.refused = 0
        self.applied = 0
        self.fault = ''

    @property
    def level(self) -> str:
        """'ok', 'warn' (the watchdog holds 0 V: degraded, no bad input) or 'error'."""
        if not self.fault:
            return 'ok'
        return 'warn' if self.fault.startswith('watchdog') else 'error'

    def apply(self, command: float | None) -> float:
        """The voltage to apply for ``command`` (None: no fresh command -> 0 V).

        A fault (watchdog, refused non-finite command, several publishers) lasts until a
        finite command is applied again; the counters keep the history.
        """
        if command is None:
            return 0.0
        if not math.isfinite(command):
            self.non_finite += 1
            self.fault = 'non-finite command refused: 0 V'
            return 0.0
        self.applied += 1
        self.fault = ''                   # a good command: the cause has ended
        v_max = self.v_max
        if abs(command) > v_max:
            self.saturated += 1
            return v_max if command > 0 else -v_max
        return float(command)

    def watchdog_fault(self, timeout: float) -> None:
        """Record a missing command."""
        self.watchdog += 1
        self.fault = f'watchdog: no command within {timeout:g} s, holding 0 V'

    def refuse_multiple(self, names: list[str]) -> None:
        """Record a sample refused because several nodes publish commands."""
        self.refused += 1
        self.fault = f'more than one motor_command publisher: {", ".join(names)}'

    def counters(self) -> dict[str, int]:
        """Counts for diagnostics."""
        return {'applied': self.applied, 'saturated': self.saturated,
                'non_finite': self.non_finite, 'watchdog': self.watchdog,
                'refused_multiple_publishers': self.refused}


#: Largest magnitude an input value may have (rad, N m, V, kg, rad/s^k): beyond it a value
#: is taken for garbage (a misread field, an uninitialised buffer) and held like a NaN.
INPUT_BOUND = 1e6


class HoldLast:
    """The nodes' rule for bad input values: hold the last good one.

    ``value(name, x)`` returns ``x`` when it is finite and within ``bound``, else the last
    good value of input ``name`` (counted in ``held[name]``), or None when there has been
    none yet (the caller skips the sample).  A controller or estimator fed through it never
    sees a non-finite or absurd value, so its state cannot be poisoned; the sample still
    completes (lockstep goes on) with the input frozen for that sample.
    """

    def __init__(self, bound: float = INPUT_BOUND) -> None:
        self.bound = positive(bound, 'bound')
        self.last: dict[str, float] = {}
        self.held: dict[str, int] = {}

    def good(self, x: float) -> bool:
        """True for a finite value within the bound."""
        return isinstance(x, (int, float)) and math.isfinite(x) and abs(x) <= self.bound

    def value(self, name: str, x: float) -> float | None:
        """``x``, or the last good value of ``name`` in its place (None: none yet)."""
        if self.good(x):
            self.last[name] = float(x)
            return float(x)
        self.held[name] = self.held.get(name, 0) + 1
        return self.last.get(name)

    def values(self, name: str, xs: list[float]) -> list[float] | None:
        """The same rule for a vector input (held whole when any element is bad)."""
        if all(self.good(x) for x in xs):
            self.last[name] = list(map(float, xs))   # type: ignore[assignment]
            return list(map(float, xs))
        self.held[name] = self.held.get(name, 0) + 1
        return self.last.get(name)                  # type: ignore[return-value]


class DivergenceMonitor:
    """The plant's and the bridge's e-stop: trip on a diverging arm, latch until reset.

    Each sample, :meth:`update` gets the measured motor angle (rad), the beam deflection
    (rad, theta_m - theta_t, from the gauge as G / c), whether the command was saturated
    and, when one is known, the tip reference (rad).  It trips, naming the limit and the
    value, on the first of:

    * the motor angle beyond ``limits.motor_angle``;
    * the deflection's amplitude beyond ``limits.deflection``: with ``omega`` (the first
      mode, rad/s) the amplitude of the free vibration through the present deflection and
      its rate, sqrt(delta^2 + (delta' / omega)^2), so a growing swing trips a quarter
      period before its peak; without it, abs(delta);
    * the motor speed beyond ``limits.motor_speed`` (when > 0);
    * the tip (theta_m - delta) farther than ``limits.tracking_error`` from every value the
      tip reference took over the last :attr:`LAG_WINDOW` s (so a shaped or lagging loop may
      trail a move, and an arm at rest must stay by its reference);
    * the command saturated for longer than ``limits.saturation_time``.

    Rates are differences over :attr:`SPAN` samples (20 ms at 500 Hz: a fifth of the gauge
    noise of a one-sample difference, 0.15 rad of phase at 7.3 rad/s).  :attr:`tripped`
    stays set (0 V on the motor) until :meth:`reset`.

    Parameters
    ----------
    limits : flexarm_core.platforms.SafetyLimits
        The bounds (rad, rad, s, rad, rad/s).
    dt : float
        Sample time (s).
    omega : float, optional
        First natural frequency of the arm (rad/s) for the deflection amplitude.
    """

    SPAN = 10
    LAG_WINDOW = 2.0
    """s: longer than the longest shaper of the shipped platforms (ZVD on the glass arm,
    1.93 s), the time a loop may trail its reference."""

    def __init__(self, limits: Any, dt: float, omega: float | None = None) -> None:
        self.limits = limits
        self.dt = positive(dt, 'dt')
        self.omega = None if omega is None else positive(omega, 'omega')
        self.tripped = ''
        self.trips = 0
        self.distance = 0.0
        """rad: the tip's distance from the reference's range at the last update."""
        self._saturated_for = 0.0
        self._hist: deque[tuple[float, float]] = deque(maxlen=self.SPAN + 1)
        self._k = 0
        self._ref_lo: deque[tuple[int, float]] = deque()     # sliding min / max of the
        self._ref_hi: deque[tuple[int, float]] = deque()     # reference over the window

    def update(self, theta_m: float, deflection: float, saturated: bool,
               reference: float | None = None) -> str:
        """Check one sample; the trip reason ('' while none)."""
        if self.tripped:
            return self.tripped
        lim = self.limits
        self._saturated_for = self._saturated_for + self.dt if saturated else 0.0
        hist = self._hist
        hist.append((theta_m, deflection))
        span = (len(hist) - 1) * self.dt
        speed = rate = 0.0
        if span > 0:
            speed = (theta_m - hist[0][0]) / span
            rate = (deflection - hist[0][1]) / span
        amplitude = abs(deflection)
        if self.omega is not None and len(hist) == self.SPAN + 1:    # a full difference
            mid = 0.5 * (deflection + hist[0][1])
            amplitude = max(amplitude, math.hypot(mid, rate / self.omega))
        far = self.distance = self._away(reference, theta_m - deflection)
        reason = ''
        if not math.isfinite(theta_m) or abs(theta_m) > lim.motor_angle:
            reason = (f'motor angle {theta_m:.4g} rad beyond the limit '
                      f'{lim.motor_angle:.4g} rad')
        elif not math.isfinite(amplitude) or amplitude > lim.deflection:
            what = 'beam deflection' if amplitude == abs(deflection) else \
                'beam deflection amplitude (deflection and its rate)'
            reason = f'{what} {amplitude:.4g} rad beyond the limit {lim.deflection:.4g} rad'
        elif lim.motor_speed > 0 and abs(speed) > lim.motor_speed:
            reason = (f'motor speed {speed:.4g} rad/s beyond the limit '
                      f'{lim.motor_speed:.4g} rad/s')
        elif far > lim.tracking_error:
            reason = (f'tip {theta_m - deflection:.4g} rad {far:.4g} rad away from the '
                      f'reference (its range over the last {self.LAG_WINDOW:g} s), beyond the '
                      f'limit {lim.tracking_error:.4g} rad')
        elif self._saturated_for > lim.saturation_time + 1e-12:
            reason = (f'command saturated for {self._saturated_for:.4g} s, beyond the limit '
                      f'{lim.saturation_time:.4g} s')
        if reason:
            self.tripped = f'divergence: {reason}: 0 V until ~/reset'
            self.trips += 1
        return self.tripped

    def _away(self, reference: float | None, tip: float) -> float:
        """Distance of ``tip`` from the reference's range over the window (0 without one)."""
        self._k += 1
        k, lo, hi = self._k, self._ref_lo, self._ref_hi
        if reference is None or not math.isfinite(reference):
            lo.clear()
            hi.clear()
            return 0.0
        span = int(round(self.LAG_WINDOW / self.dt))
        while lo and lo[-1][1] >= reference:
            lo.pop()
        lo.append((k, reference))
        while hi and hi[-1][1] <= reference:
            hi.pop()
        hi.append((k, reference))
        while lo[0][0] <= k - span:
            lo.popleft()
        while hi[0][0] <= k - span:
            hi.popleft()
        return max(lo[0][1] - tip, tip - hi[0][1], 0.0)

    def reset(self) -> None:
        """Clear a trip (the ``~/reset`` service)."""
        self.tripped = ''
        self._saturated_for = 0.0
        self._hist.clear()
        self._ref_lo.clear()
        self._ref_hi.clear()


class CommandAge:
    """The stale-command rule of the plant and the bridge (realtime).

    A stamped command says which sample it answers.  At sample ``k`` the newest command,
    answering sample ``j``, has the age ``k - j`` samples.  The rule (:meth:`decide`):

    * age 0: applied (``fresh``);
    * age 1 ... ``max_age``: applied, the last fresh command held (``late``);
    * older: never applied, 0 V (``stale``);
    * no command yet: 0 V (``missing``);
    * a command for a sample not published yet (age < 0): refused, 0 V (``future``).

    So the command in force is never older than ``max_age`` samples, which is bounded by
    the delay the controller's loop tolerates (:func:`flexarm_core.deadline.delay_margin`).
    The counts keep the history; :meth:`bad_fraction` gives the share of 0 V samples over
    the last ``window`` samples (for the node's WARN).

    Parameters
    ----------
    max_age : int
        Oldest command applied (samples, >= 0).
    window : int
        Samples of the recent history (>= 1).
    """

    CAUSES = ('fresh', 'late', 'stale', 'missing', 'future')

    def __init__(self, max_age: int, window: int = 500) -> None:
        self.max_age = non_negative_int(max_age, 'max_command_age')
        self.counts = dict.fromkeys(self.CAUSES, 0)
        self.oldest_applied = 0
        self._recent: deque[bool] = deque()
        self._window = non_negative_int(window, 'window', low=1)
        self._n_bad = 0

    def classify(self, k: int, answered: int | None) -> str:
        """The cause for sample ``k`` of the newest command answering ``answered`` (uncounted)."""
        if answered is None:
            return 'missing'
        age = k - answered
        return ('future' if age < 0 else 'fresh' if age == 0 else
                'late' if age <= self.max_age else 'stale')

    def record(self, cause: str, age: int = 0) -> bool:
        """Count one sample of ``cause``; True when its command is applied."""
        ok = cause in ('fresh', 'late')
        if ok:
            self.oldest_applied = max(self.oldest_applied, int(age))
        self.counts[cause] += 1
        rec = self._recent
        rec.append(not ok)
        self._n_bad += not ok
        if len(rec) > self._window:
            self._n_bad -= rec.popleft()
        return ok

    def decide(self, k: int, answered: int | None) -> bool:
        """True when the command answering sample ``answered`` may drive sample ``k`` (counted)."""
        return self.record(self.classify(k, answered),
                           0 if answered is None else k - answered)

    def bad_fraction(self) -> float:
        """Share of the recent samples driven at 0 V by this rule."""
        return self._n_bad / len(self._recent) if self._recent else 0.0
