"""Reference signals for the tip (steps and ramps); trajectories share this interface.

A reference returns its derivatives up to the snap: ``derivatives(t) -> (..., 5)`` with
columns position (rad), velocity (rad/s), acceleration, jerk, snap.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.validate import as_float, non_negative, positive


@runtime_checkable
class Reference(Protocol):
    """What a controller needs from a reference."""

    start: float
    target: float

    @property
    def end_time(self) -> float:
        """Time (s) after which the reference is constant."""

    def derivatives(self, t: ArrayLike) -> NDArray[np.float64]:
        """Position..snap at times ``t``, shape ``(..., 5)``."""


@dataclass(frozen=True)
class Step:
    """Step from ``start`` to ``target`` (rad) at ``t0`` (s)."""

    target: float
    start: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        as_float(self.target, 'reference.target')
        as_float(self.start, 'reference.start')
        non_negative(self.t0, 'reference.t0')

    @property
    def end_time(self) -> float:
        """Time of the step (s)."""
        return self.t0

    @property
    def breakpoints(self) -> list[float]:
        """Times where the reference is not smooth (s)."""
        return [self.t0]

    def derivatives(self, t: ArrayLike) -> NDArray[np.float64]:
        """Position (and zero derivatives) at ``t``."""
        tt = np.asarray(t, dtype=float)
        out = np.zeros(tt.shape + (5,))
        out[..., 0] = np.where(tt >= self.t0, self.target, self.start)
        return out


@dataclass(frozen=True)
class Ramp:
    """Ramp of slope ``slope`` (rad/s, > 0) from ``start`` to ``target`` beginning at ``t0``."""

    target: float
    slope: float
    start: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        as_float(self.target, 'reference.target')
        positive(self.slope, 'reference.slope')
        non_negative(self.t0, 'reference.t0')

    @property
    def end_time(self) -> float:
        """End of the ramp (s)."""
        return self.t0 + abs(self.target - self.start) / self.slope

    @property
    def breakpoints(self) -> list[float]:
        """Times where the reference is not smooth (s)."""
        return [self.t0, self.end_time]

    def derivatives(self, t: ArrayLike) -> NDArray[np.float64]:
        """Position and velocity at ``t``."""
        tt = np.asarray(t, dtype=float)
        sgn = math.copysign(1.0, self.target - self.start)
        moving = (tt >= self.t0) & (tt < self.end_time)
        out = np.zeros(tt.shape + (5,))
        pos = self.start + sgn * self.slope * np.clip(tt - self.t0, 0.0, None)
        out[..., 0] = np.where(tt >= self.end_time, self.target, np.where(tt < self.t0,
                                                                          self.start, pos))
        out[..., 1] = np.where(moving, sgn * self.slope, 0.0)
        return out


@dataclass(frozen=True)
class Superposition:
    """A reference plus moves added to it: how a goal joins a motion in progress.

    ``derivatives = base.derivatives + sum(m.derivatives for m in moves)``: each move is a
    displacement (``start`` 0) that is at rest before its own start time, so the sum has
    the base's position, velocity, acceleration and jerk at the instant a move joins (the
    joint is as smooth as the move's start), and ends at rest at ``base.target +
    sum(m.target)`` once every part has ended.
    """

    base: Reference
    moves: tuple[Reference, ...]

    def __post_init__(self) -> None:
        for i, m in enumerate(self.moves):
            if m.start != 0.0:
                raise ConfigError(f'a displacement starts at 0, got {m.start!r}', None,
                                  f'moves[{i}].start')

    @property
    def start(self) -> float:
        """Initial angle (rad): the base's."""
        return self.base.start

    @property
    def target(self) -> float:
        """Final angle (rad)."""
        return self.base.target + sum(m.target for m in self.moves)

    @property
    def end_time(self) -> float:
        """Time (s) after which every part is constant."""
        return max([self.base.end_time, *(m.end_time for m in self.moves)])

    @property
    def breakpoints(self) -> list[float]:
        """Times where a part is not smooth (s)."""
        out: list[float] = []
        for part in (self.base, *self.moves):
            out += list(getattr(part, 'breakpoints', [part.end_time]))
        return sorted(out)

    def derivatives(self, t: ArrayLike) -> NDArray[np.float64]:
        """Position..snap of the sum at ``t``, shape ``(..., 5)``."""
        out = np.array(self.base.derivatives(t), dtype=float)
        for m in self.moves:
            out = out + m.derivatives(t)
        return out


REFERENCE_TYPES = ('step', 'ramp')


def reference_from_config(cfg: dict, source: str | None = None) -> Reference:
    """Build a step or ramp from a scenario's ``reference`` mapping."""
    from flexarm_core.validate import check_keys
    kind = cfg.get('type', 'step')
    if kind == 'step':
        check_keys(cfg, {'type', 'target', 'start', 't0'}, {'target'}, 'reference', source)
        return Step(float(cfg['target']), float(cfg.get('start', 0.0)),
                    float(cfg.get('t0', 0.0)))
    if kind == 'ramp':
        check_keys(cfg, {'type', 'target', 'start', 't0', 'slope'}, {'target', 'slope'},
                   'reference', source)
        return Ramp(float(cfg['target']), float(cfg['slope']), float(cfg.get('start', 0.0)),
                    float(cfg.get('t0', 0.0)))
    raise ConfigError(f'unknown reference type {kind!r} (known: {", ".join(REFERENCE_TYPES)})',
                      source, 'reference.type')
