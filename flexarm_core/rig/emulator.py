"""The rig emulator: the scenario's arm behind the byte protocol (no ROS)."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from flexarm_core.errors import ConfigError
from flexarm_core.rig.protocol import (Command, encode_sample, FLAG_STALE, FLAG_WATCHDOG,
                                       MICROVOLT, Sample)
from flexarm_core.safety import CommandGuard
from flexarm_core.validate import non_negative_int, positive


class RigEmulator:
    """The arm of a scenario behind the byte protocol.

    Parameters
    ----------
    scenario : flexarm_core.scenario.Scenario
        Platform, model, payload, sample time, noise and seed.
    watchdog : float
        Firmware watchdog (s): no valid command for this long -> 0 V (flag bit 0).
    max_command_age : int
        Oldest command applied (samples between the one it answers and the present one);
        an older one, or one answering a sample not sent yet, gives 0 V (flag bit 2,
        counted in ``stale``).
    """

    def __init__(self, scenario: Any, watchdog: float = 0.05, max_command_age: int = 3) -> None:
        from flexarm_core.simulation import BatchPlant
        self.scenario = scenario
        self.dt = float(scenario.sample_time)
        self.watchdog = positive(watchdog, 'watchdog')
        self.max_command_age = non_negative_int(max_command_age, 'max_command_age')
        self.stale = 0                   # samples at 0 V because the command was too old
        self.plant = scenario.build_plant()
        self.stepper = BatchPlant([self.plant], 1, self.dt)
        self.sensors = scenario.sensors()
        self.resolution = float(scenario.platform.sensors.encoder_resolution)
        if not self.resolution > 0:
            raise ConfigError('must be > 0 for a rig (counts)', scenario.source,
                              'sensors.encoder_resolution')
        self.rng = np.random.default_rng(scenario.seed)
        self.guard = CommandGuard(scenario.platform.actuator.v_max)
        ref = scenario.build_reference()
        self.x = self.plant.initial_state(ref.start)[None, :]
        self.k = 0
        self.command: float | None = None
        self.command_seq = -1            # the sample the command in force answered
        self.applied = 0.0               # the volts held over the last sample interval
        self.last_command_wall = -math.inf
        self.log: dict[str, list[float]] = {'t': [], 'theta_m': [], 'theta_t': [],
                                            'g_coup': [], 'command': [], 'lag': []}

    def sample_frame(self, now: float | None = None) -> bytes:
        """The SAMPLE frame of sample k (the state at wall time ``now``, monotonic s)."""
        y = self.stepper.output(self.x, np.zeros((1, 2)))
        self._y = y
        theta_m, raw, _ = self.sensors.sample(y, 2, self.rng)
        counts = int(round(float(theta_m[0]) / self.resolution))
        flags = FLAG_WATCHDOG if self._stale(now) else 0
        if self._too_old:
            flags |= FLAG_STALE
        return encode_sample(Sample(self.k, counts, int(round(float(raw[0]) / MICROVOLT)),
                                    flags, self.applied))

    def receive(self, frames: list[Any], now: float) -> None:
        """Take the newest COMMAND among ``frames`` (others ignored)."""
        for f in frames:
            if isinstance(f, Command):
                self.command = f.volts
                self.command_seq = f.seq
                self.last_command_wall = now

    def _stale(self, now: float | None = None) -> bool:
        now = time.monotonic() if now is None else now
        return now - self.last_command_wall > self.watchdog

    _too_old = False                     # the last step refused the command by its age

    def step(self, now: float | None = None) -> float:
        """Advance one sample with the command in force; returns the applied volts."""
        age = self.k - self.command_seq
        self._too_old = False
        if self._stale(now):
            if self.command is not None:
                self.guard.watchdog_fault(self.watchdog)
            v = 0.0
        elif not 0 <= age <= self.max_command_age:
            self._too_old = True         # the host's answer came too late (or too early)
            self.stale += 1
            v = 0.0
        else:
            v = self.guard.apply(self.command)
        self.x = self.stepper.step(self.x, np.array([[v, 0.0]]))
        self.applied = float(v)          # reported in the next SAMPLE frame
        y = self._y
        # lag: samples between this one and the one the command in force answered (0 when
        # the host answers each sample within its period; -1 before any command)
        lag = self.k - self.command_seq if self.command_seq >= 0 else -1
        for key, val in (('t', self.k * self.dt), ('theta_m', y[0, 0]), ('theta_t', y[0, 1]),
                         ('g_coup', y[0, 2]), ('command', v), ('lag', lag)):
            self.log[key].append(float(val))
        self.k += 1
        return v

    def save(self, path: str) -> None:
        """Write the emulator's ground truth (npz) and its safety counters."""
        np.savez(path, **{k: np.asarray(v) for k, v in self.log.items()},
                 **{f'guard_{k}': v for k, v in self.guard.counters().items()},
                 stale=self.stale, max_command_age=self.max_command_age)
