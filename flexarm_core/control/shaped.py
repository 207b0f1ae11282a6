"""Input-shaped reference in front of the motor PD: the ``shaped`` controller.

The peer the thesis' controllers are compared with (issue 15): no feedback from the
beam, only the reference made free of the beam's mode by an input shaper
(:mod:`flexarm_core.shaping`).  theta_rm(t) = sum_i A_i theta_rt(t - t_i), and likewise for
the reference's derivatives, with the delays rounded to whole samples; before the first
sample the reference is held at its first value.  The motor PD (3.3)-(3.4), with its
coupling compensation (2.4), then makes theta_m follow theta_rm.

The shaper is designed for the mode given (``frequency`` in Hz > 0, ``damping``), or, with
``frequency: 0`` (the default), for the arm's closed-loop mode at ``design_payload``
(0, the default: the scenario's payload): the beam on the motor PD's hub,
:func:`flexarm_core.control.modes.closed_loop_mode`.  ``shaper: si`` is the specified-insensitivity
shaper over the band f (1 -+ ``insensitivity``/2) at ``vtol``.  ``modes: 2`` shapes for the
first two closed-loop modes of the scenario's own (linear) plant model at ``design_payload``
(``two_mass``, ``distributed``; :func:`flexarm_core.control.modes.closed_loop_modes`): one shaper
of the kind per mode, convolved (:func:`flexarm_core.shaping.convolve`).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Controller, Measurement, register
from flexarm_core.control.modes import closed_loop_mode, plant_modes_shaper
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError
from flexarm_core.shaping import design_shaper, KINDS, Shaper
from flexarm_core.validate import check_keys, non_negative

SHAPED_KEYS = MOTOR_KEYS | {'type', 'shaper', 'frequency', 'damping', 'vtol',
                            'insensitivity', 'modes', 'design_payload'}


@register('shaped')
class ShapedController(Controller):
    """The motor PD on an input-shaped tip reference."""

    node_defaults = {'shaper': 'zvd', 'frequency': 0.0, 'damping': 0.0, 'vtol': 0.05,
                     'insensitivity': 0.4, 'modes': 1, 'design_payload': 0.0, 'a': 0.02,
                     'compensate_coupling': True, 'km': 'thesis'}
    tunable = ('shaper', 'frequency', 'damping', 'vtol', 'insensitivity', 'modes',
               'design_payload')

    def __init__(self, inner: MotorPD, shaper: Shaper, dt: float) -> None:
        super().__init__(inner)
        self.shaper = shaper
        self.dt = dt
        self.delays = np.round(shaper.times / dt).astype(int)
        self._history: deque[Array] = deque(maxlen=int(self.delays[-1]) + 1)

    def reset(self, batch: int = 1) -> None:
        """Forget the reference history."""
        super().reset(batch)
        self._history.clear()

    def _shaped(self, ref: Array) -> Array:
        """sum_i A_i ref(k - d_i), the reference (5,) or (B, 5) of this sample shaped."""
        r = np.asarray(ref, dtype=float)
        if not self._history:
            self._history.extend([r] * self._history.maxlen)   # held before the start
        self._history.append(r)
        n = len(self._history)
        out = np.zeros_like(r)
        for a, d in zip(self.shaper.amplitudes, self.delays):
            out = out + a * self._history[n - 1 - d]
        return out

    def reference_signal(self, ref: Array) -> Array:
        """The shaped reference position (analog inner loop: theta_rm)."""
        return self._shaped(ref)[..., 0]

    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """theta_rm: the shaped reference position, shape (B,)."""
        r = self._shaped(ref)[..., 0]
        return np.broadcast_to(r, meas.theta_m.shape).astype(float)

    def reference_delay(self) -> float:
        """The shaper's duration as applied: its last impulse, in whole samples (s)."""
        return float(self.delays[-1] * self.dt)

    def status(self) -> dict[str, Any]:
        """The shaper in use."""
        return self.shaper.as_dict()

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'ShapedController':
        """Build from a scenario controller mapping.

        Keys: motor PD keys, shaper (zv|zvd|zvdd|ei|si), frequency (Hz; 0: the closed-loop
        mode), damping (-), vtol (-), insensitivity (-, si), modes (1 or 2: the first two
        modes of the scenario's linear plant, frequency 0), design_payload (kg; 0: the
        scenario's payload).
        """
        check_keys(cfg, SHAPED_KEYS, set(), 'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        kind = str(cfg.get('shaper', 'zvd'))
        try:
            if kind not in KINDS:
                raise ConfigError(f'must be one of {", ".join(KINDS)}, got {kind!r}',
                                  key='controller.shaper')
            f = non_negative(cfg.get('frequency', 0.0), 'controller.frequency')
            vtol, width = float(cfg.get('vtol', 0.05)), cfg.get('insensitivity', 0.4)
            modes = cfg.get('modes', 1)
            if modes not in (1, 2) or isinstance(modes, bool):
                raise ConfigError(f'must be 1 or 2, got {modes!r}', key='controller.modes')
            if modes == 2:
                return cls(MotorPD(pd), _two_mode_shaper(cfg, context, pd, kind, f, vtol,
                                                         width), context.dt)
            if f == 0.0:
                m = non_negative(cfg.get('design_payload', 0.0), 'controller.design_payload')
                m = m or context.payload                 # 0: the scenario's payload
                f, z = closed_loop_mode(context.platform, m,
                                        _time_constant(cfg, pd, context.platform.actuator),
                                        pd.km)
            else:
                z = float(cfg.get('damping', 0.0))
            sh = design_shaper(kind, f, z, vtol, width)
        except ConfigError as exc:
            key = exc.key if exc.key and exc.key.startswith('controller.') else \
                f'controller.{exc.key}' if exc.key else None
            msg = str(exc).split(': ', 1)[-1] if exc.key else str(exc)
            raise ConfigError(msg, context.source, key) from None
        return cls(MotorPD(pd), sh, context.dt)


def _two_mode_shaper(cfg: dict[str, Any], context: Any, pd: Any, kind: str, f: float,
                     vtol: float, width: Any) -> Shaper:
    """One ``kind`` shaper for each of the plant's first two closed-loop modes, convolved."""
    from flexarm_core.models.builders import build_model
    if f != 0.0:
        raise ConfigError('modes: 2 takes both modes from the plant model: frequency must '
                          f'be 0, got {f:g}', key='controller.frequency')
    m = non_negative(cfg.get('design_payload', 0.0), 'controller.design_payload')
    spec = getattr(context, 'model_spec', None) or {'type': 'single_mass'}
    model = build_model(context.platform, m or context.payload, spec, context.source)
    try:
        return plant_modes_shaper(kind, model, context.platform, _time_constant(cfg, pd,
                                  context.platform.actuator), pd.km, vtol, width)
    except ConfigError as exc:
        raise ConfigError(str(exc).split(': ', 1)[-1], key='controller.modes') from None


def _time_constant(cfg: dict[str, Any], pd: Any, act: Any) -> float:
    """The motor loop's a (s): given, or from the gains (3.4), a = sqrt(Jm / (Kpm Km))."""
    return float(cfg['a']) if 'a' in cfg else float(np.sqrt(act.jm / (pd.kpm * pd.km)))
