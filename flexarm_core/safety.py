"""Command safety of the plant and the hardware bridge (not of the controllers).

:class:`CommandGuard` turns a requested motor command into the applied one: non-finite
commands and missing ones (watchdog) become 0 V and are counted, the rest is saturated to
+-v_max; while more than one node publishes commands, 0 V is applied.
"""

from __future__ import annotations

import math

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
