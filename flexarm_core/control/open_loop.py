"""Open-loop control by dynamic inversion (chapter 3, Fig. 3.1).

The inverted motor reference (3.6)/(3.8) of the tip trajectory is played through the motor
PD inner loop; nothing from the beam is fed back (the coupling-torque compensation (2.4)
of the inner loop is optional).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, register
from flexarm_core.control.linear import LinearController, passthrough
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError
from flexarm_core.trajectory.inversion import INVERSIONS
from flexarm_core.validate import check_keys, positive


@dataclass(frozen=True)
class OpenLoopConfig:
    """Inversion settings.

    Attributes
    ----------
    inversion : str
        ``none``, ``beam`` (3.6) or ``system`` (3.8).
    omega0 : float
        Model natural frequency used by the inversion (rad/s).
    a : float
        Motor-loop time constant assumed by (3.8) (s).
    """

    inversion: str
    omega0: float
    a: float

    def __post_init__(self) -> None:
        if self.inversion not in INVERSIONS:
            raise ConfigError(f'must be one of {INVERSIONS}, got {self.inversion!r}',
                              key='controller.inversion')
        positive(self.omega0, 'controller.omega0')
        positive(self.a, 'controller.a')


@register('open_loop')
class OpenLoopController(LinearController):
    """theta_rm = inversion of the reference derivatives; V from the motor PD."""

    node_defaults = {'a': 0.00888, 'inversion': 'system', 'compensate_coupling': True,
                     'km': 'thesis'}

    feedforward_only = True

    def __init__(self, inner: MotorPD, config: OpenLoopConfig) -> None:
        self.config = config
        super().__init__(inner, passthrough(), inner.config.dt)

    def reference_weights(self) -> Array:
        """(3.6) or (3.8) as weights on the reference and its four derivatives."""
        c = self.config
        w2 = c.omega0 ** 2
        if c.inversion == 'none':
            return np.array([1.0, 0.0, 0.0, 0.0, 0.0])
        if c.inversion == 'beam':
            return np.array([1.0, 0.0, 1.0 / w2, 0.0, 0.0])
        a = c.a
        return np.array([1.0, 2 * a, a ** 2 + 1.0 / w2, 2 * a / w2, a ** 2 / w2])

    def status(self) -> dict[str, Any]:
        """Inversion in use."""
        return {'inversion': self.config.inversion, 'omega0': self.config.omega0,
                'a': self.config.a}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'OpenLoopController':
        """Keys: motor PD keys, ``inversion``, model ``payload`` (kg) or ``omega0`` (rad/s)."""
        check_keys(cfg, MOTOR_KEYS | {'type', 'inversion', 'payload', 'omega0'}, set(),
                   'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        if 'omega0' in cfg and 'payload' in cfg:
            raise ConfigError('give payload or omega0, not both', context.source,
                              'controller.omega0')
        if 'omega0' in cfg:
            w0 = positive(cfg['omega0'], 'controller.omega0', context.source)
        else:
            m = positive(cfg.get('payload', context.payload), 'controller.payload',
                         context.source)
            w0 = context.platform.omega0(m)
        a = math.sqrt(context.platform.actuator.jm / (pd.kpm * pd.km))
        return cls(MotorPD(pd), OpenLoopConfig(str(cfg.get('inversion', 'system')), w0, a))
