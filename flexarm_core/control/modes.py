"""The beam's modes as the motor loop sees them, and shapers designed on them.

The closed-loop mode a shaper is designed for is the lightly damped pole pair of the linear
plant under the motor PD (3.3)-(3.4) with its coupling compensation (2.4), closed
continuously (:func:`flexarm_core.control.servo.analog_servo`); python-control gives the
poles.  The shaper mathematics is :mod:`flexarm_core.shaping`'s.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexarm_core.control.motor import gains_from_a, MotorPDConfig
from flexarm_core.control.servo import analog_servo
from flexarm_core.errors import ConfigError
from flexarm_core.models.base import LinearModel
from flexarm_core.models.lumped import single_mass_model
from flexarm_core.shaping import convolve, design_shaper, LIGHTLY_DAMPED, Shaper
from flexarm_core.validate import positive


def closed_loop_modes(model: Any, platform: Any, a: float = 0.02, km: float | None = None
                      ) -> list[tuple[float, float]]:
    """Every vibratory mode of a linear plant ``model`` under the motor PD, by frequency.

    As :func:`closed_loop_mode`, for any linear model of the arm (two masses, the
    distributed beam: their first and second modes as the motor loop sees them): the
    complex pole pairs of the continuous closed loop damped under :data:`LIGHTLY_DAMPED`, as
    (frequency (Hz), damping ratio), in increasing frequency.
    """
    if not isinstance(model, LinearModel):
        raise ConfigError(f'the modes need a linear model, got {type(model).__name__}',
                          key='model')
    act = platform.actuator
    k = act.km if km is None else positive(km, 'km')
    g = gains_from_a(act.jm, act.nu, k, positive(a, 'a'))
    pd = MotorPDConfig(g.kpm, g.kvm, act.nr, k, 1e-3, compensate_coupling=True)
    servo = analog_servo(model, pd)
    import control                          # python-control: imported when used (slow)
    poles = control.poles(control.ss(servo.a, servo.b, servo.c, servo.d))
    out = []
    for p in sorted((p for p in poles if p.imag > 1e-9), key=abs):
        z = float(-p.real / abs(p))
        if z < LIGHTLY_DAMPED:                # the beam's modes, not the motor loop's pair
            out.append((float(abs(p) / (2 * np.pi)), 0.0 if abs(z) < 1e-12 else z))
    return out


def plant_modes_shaper(kind: str, model: Any, platform: Any, a: float = 0.02,
                       km: float | None = None, vtol: float = 0.05,
                       insensitivity: float = 0.4, modes: int = 2) -> Shaper:
    """One ``kind`` shaper per closed-loop mode of ``model`` (its first ``modes``), convolved.

    The modes are :func:`closed_loop_modes` of the linear plant under the motor PD of
    time constant ``a`` (s); the result is :func:`convolve` of the per-mode designs.

    Raises
    ------
    ConfigError
        ``modes`` when the model is not linear or has fewer vibratory modes.
    """
    try:
        found = closed_loop_modes(model, platform, a, km)
    except ConfigError as exc:
        raise ConfigError(f'{modes} modes need a linear plant model: {exc}',
                          key='modes') from None
    if len(found) < modes:
        kind_name = getattr(model, 'name', type(model).__name__)
        raise ConfigError(f'{modes} modes, but the {kind_name} model has {len(found)} '
                          'vibratory mode(s): use a two_mass or distributed model', key='modes')
    return convolve(*(design_shaper(kind, f, z, vtol, insensitivity)
                      for f, z in found[:modes]))


def closed_loop_mode(platform: Any, payload: float, a: float = 0.02,
                     km: float | None = None) -> tuple[float, float]:
    """(frequency (Hz), damping ratio) of the beam's mode under the motor PD.

    The single-mass model (2.35)-(2.42) of ``platform`` at ``payload`` (kg) with the motor
    PD of inner-loop time constant ``a`` (s) (3.4) and its coupling compensation (2.4),
    closed continuously (:func:`flexarm_core.control.servo.analog_servo`); python-control gives
    the poles, and the complex pair of least damping ratio is the mode.
    """
    act = platform.actuator
    k = act.km if km is None else positive(km, 'km')
    g = gains_from_a(act.jm, act.nu, k, positive(a, 'a'))
    pd = MotorPDConfig(g.kpm, g.kvm, act.nr, k, 1e-3, compensate_coupling=True)
    servo = analog_servo(single_mass_model(platform, positive(payload, 'payload')), pd)
    import control                          # python-control: imported when used (slow)
    poles = control.poles(control.ss(servo.a, servo.b, servo.c, servo.d))
    pair = [p for p in poles if p.imag > 1e-9]
    if not pair:
        raise ConfigError('the closed loop has no vibratory mode', key='payload')
    zeta = [-p.real / abs(p) for p in pair]
    p = pair[int(np.argmin(zeta))]
    z = float(-p.real / abs(p))
    # an undamped mode (the coupling compensation makes the hub rigid: no damping reaches
    # the beam) comes out as +-1e-17 from the eigenvalue solver: it is 0
    return float(abs(p) / (2 * np.pi)), 0.0 if abs(z) < 1e-12 else z


__all__ = ['closed_loop_mode', 'closed_loop_modes', 'plant_modes_shaper']
