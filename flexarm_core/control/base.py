"""The controller interface shared by offline simulation and the ROS nodes.

A controller is an outer loop that turns measurements and the reference into a motor-angle
reference theta_rm, plus the motor inner loop (:class:`~flexarm_core.control.motor.MotorPD`)
that turns theta_rm into the motor command V.  In ``digital`` mode (ROS graph, hardware) the
inner loop runs at the sample time inside the controller; in ``analog`` mode (offline
idealisation of the thesis' continuous inner loop) the simulator closes it inside the plant.

Batched shapes: measurements are ``(B,)`` arrays, the reference a ``(5,)`` or ``(B, 5)``
array of position..snap, outputs ``(B,)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from flexarm_core.errors import ConfigError

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """One sample of the sensors.

    Attributes
    ----------
    t : float
        Sample time (s).
    theta_m : ndarray, shape (B,)
        Encoder motor angle, link side (rad).
    g_coup : ndarray, shape (B,)
        Coupling torque from the strain gauges (N m).
    theta_t : ndarray, shape (B,), optional
        Tip angle from an external sensor (the thesis' camera system), offline only; None on
        the ROS graph and the rig.
    """

    t: float
    theta_m: Array
    g_coup: Array
    theta_t: Array | None = None


class Controller(ABC):
    """Outer loop plus motor inner loop.

    Subclasses set :attr:`name`, implement :meth:`motor_reference`, and may override
    :meth:`reset` and :meth:`status`.
    """

    name: ClassVar[str] = ''

    def __init__(self, inner: 'Any') -> None:
        self.inner = inner
        self.batch = 1
        self.last_theta_rm: Array | None = None

    def reset(self, batch: int = 1) -> None:
        """Clear the internal state for ``batch`` parallel runs."""
        self.batch = int(batch)
        self.inner.reset(batch)

    @abstractmethod
    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """Motor-angle reference theta_rm (rad), shape (B,)."""

    def command(self, meas: Measurement, ref: Array) -> Array:
        """Motor command V (volts), shape (B,), digital inner loop."""
        theta_rm = self.motor_reference(meas, ref)
        self.last_theta_rm = theta_rm
        return self.inner.command(theta_rm, meas)

    def status(self) -> dict[str, Any]:
        """Values worth publishing (gains in use, estimates); JSON-serialisable."""
        return {}

    def reference_delay(self) -> float:
        """How long after the reference's end the controller's own move ends (s).

        0 for a controller that follows the reference as given; an input shaper stretches
        it by its last impulse's time (:class:`flexarm_core.control.shaped.ShapedController`),
        so a residual vibration is measured from the end of the move it actually makes.
        """
        return 0.0


C = TypeVar('C', bound=type)
CONTROLLERS: dict[str, type[Controller]] = {}
"""Controller name -> class; filled by :func:`register`."""


def register(name: str) -> Callable[[C], C]:
    """Class decorator adding a controller to :data:`CONTROLLERS` under ``name``."""
    def deco(cls: C) -> C:
        cls.name = name
        CONTROLLERS[name] = cls
        return cls
    return deco


def build_controller(cfg: dict[str, Any], context: 'Any', source: str | None = None
                     ) -> Controller:
    """Build the controller named by ``cfg['type']`` with its ``from_config``."""
    kind = cfg.get('type')
    if kind not in CONTROLLERS:
        raise ConfigError(f'unknown controller {kind!r} (known: {", ".join(sorted(CONTROLLERS))})',
                          source, 'controller.type')
    try:
        return CONTROLLERS[kind].from_config(cfg, context)  # type: ignore[attr-defined]
    except ConfigError as exc:
        if exc.source is None and source is not None:
            raise ConfigError(str(exc), source) from None
        raise
