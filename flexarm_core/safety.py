"""Command safety of the plant and the hardware bridge (not of the controllers).

:class:`CommandGuard` turns a requested motor command into the applied one: non-finite
commands and missing ones (watchdog) become 0 V and are counted, the rest is saturated to
+-v_max; while more than one node publishes commands, 0 V is applied.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.validate import positive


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
    (rad, theta_m - theta_t, from the gauge as G / c) and whether the command was
    saturated.  Beyond ``limits.motor_angle`` or ``limits.deflection``, or saturated for
    longer than ``limits.saturation_time``, it trips: :attr:`tripped` names the limit and
    the value, and stays set (0 V on the motor) until :meth:`reset`.

    Parameters
    ----------
    limits : flexarm_core.platforms.SafetyLimits
        The bounds (rad, rad, s).
    dt : float
        Sample time (s).
    """

    def __init__(self, limits: Any, dt: float) -> None:
        self.limits = limits
        self.dt = positive(dt, 'dt')
        self.tripped = ''
        self.trips = 0
        self._saturated_for = 0.0

    def update(self, theta_m: float, deflection: float, saturated: bool) -> str:
        """Check one sample; the trip reason ('' while none)."""
        if self.tripped:
            return self.tripped
        lim = self.limits
        self._saturated_for = self._saturated_for + self.dt if saturated else 0.0
        reason = ''
        if not math.isfinite(theta_m) or abs(theta_m) > lim.motor_angle:
            reason = (f'motor angle {theta_m:.4g} rad beyond the limit '
                      f'{lim.motor_angle:.4g} rad')
        elif not math.isfinite(deflection) or abs(deflection) > lim.deflection:
            reason = (f'beam deflection {deflection:.4g} rad beyond the limit '
                      f'{lim.deflection:.4g} rad')
        elif self._saturated_for > lim.saturation_time + 1e-12:
            reason = (f'command saturated for {self._saturated_for:.4g} s, beyond the limit '
                      f'{lim.saturation_time:.4g} s')
        if reason:
            self.tripped = f'divergence: {reason}: 0 V until ~/reset'
            self.trips += 1
        return self.tripped

    def reset(self) -> None:
        """Clear a trip (the ``~/reset`` service)."""
        self.tripped = ''
        self._saturated_for = 0.0
