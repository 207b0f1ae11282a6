"""Wave-based control, chapter 6 (Fig. 6.5 wave-absorb, Fig. 6.13 force waves).

Rotational form, link side: X0 = theta_m (motor, the actuator end), X1 = the tip angle
estimated from the strain gauges, theta_te = theta_m - G_coup / c_e (2.68), f = G_coup.

* Wave-absorb (6.2)-(6.6): G1(s) = k/(m s^2 + c s + k), k = alpha m (w0^2 = k/m), best
  damping c = sqrt(k m) (Table 6.1 prints c = 0.0169 = k m; sqrt(k m) = 0.130, THESIS-NOTES).
  The returning wave B0 = G1 (X1 - G1 A0), A0 = X0 - B0 (6.5) is computed by the two G1
  blocks in feedback (a linear block on theta_m and G_coup), and the motor reference is the
  launch wave plus the returning wave, theta_rm = X_trgt/2 + B0: the launch input settles at
  half the target, since at rest A0 = B0 = X_trgt/2 (6.6).
* Force waves (6.7)-(6.8): A = (x0 + integral f/Z dt)/2, B = (x0 - integral f/Z dt)/2; the
  command is theta_rm = X_trgt/2 + B = X_trgt/2 + (theta_m - integral G_coup/Z dt)/2.  At rest
  theta_m = theta_rm, so theta_m(inf) = X_trgt - (1/Z) integral G_coup dt, and the momentum
  balance of the payload makes that integral vanish when G_coup is the whole torque on it:
  no steady-state error whatever the nonlinearity.  Default Z = sqrt(k m).

In rotational units the "mass" is J = m l^2 (kg m^2), k = J w0^2 (N m/rad), c and Z in
N m s/rad; for the 1 m glass-fibre link these equal Table 6.1's numbers.

Second manoeuvre (6.5.2): at ``second_move_at`` the launch wave gets an extra half of the
remaining error X_trgt - X1, measured at rest.

X1 is the strain-gauge tip estimate by default (``x1: estimate``, what the ROS graph has).
With the nonlinear model of (2.67) the estimate carries the whole torque on the payload,
whose integral vanishes, so the returning wave ends exact and wave-absorb has no steady-state
error either.  The thesis' error (growing with the steepness of the launch ramp) appears when
X1 is the tip *position* (``x1: tip_sensor``, the camera of section 2.6.2, offline only): the
linear wave transfer functions then see the nonlinear deflection.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Measurement, register
from flexarm_core.control.linear import LinearController, LinearOuterLoop, tf_block
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError
from flexarm_core.validate import check_keys, positive


@dataclass(frozen=True)
class WaveConfig:
    """Wave controller settings (rotational, SI).

    Attributes
    ----------
    mode : str
        ``'absorb'`` (Fig. 6.5) or ``'force'`` (Fig. 6.13).
    m : float
        Inertia of the "mass" J = m_p l^2 (kg m^2).
    k : float
        Stiffness (N m/rad), default J w0^2.
    c : float
        Damping of G1 (N m s/rad), default sqrt(k m).
    z : float
        Wave impedance of the force waves (N m s/rad), default sqrt(k m).
    c_e : float
        Stiffness of the tip estimate (2.68) (N m/rad).
    second_move_at : float
        Time of the second manoeuvre (s), 0 = none.
    """

    mode: str
    m: float
    k: float
    c: float
    z: float
    c_e: float
    second_move_at: float = 0.0
    x1: str = 'estimate'

    def __post_init__(self) -> None:
        if self.x1 not in ('estimate', 'tip_sensor'):
            raise ConfigError(f"must be 'estimate' or 'tip_sensor', got {self.x1!r}",
                              key='controller.x1')
        if self.mode not in ('absorb', 'force'):
            raise ConfigError(f"must be 'absorb' or 'force', got {self.mode!r}",
                              key='controller.mode')
        for key in ('m', 'k', 'c', 'z', 'c_e'):
            positive(getattr(self, key), f'controller.{key}')
        if self.second_move_at < 0:
            raise ConfigError(f'must be >= 0, got {self.second_move_at}',
                              key='controller.second_move_at')

    def g1(self) -> tuple[Array, Array]:
        """G1(s) = k / (m s^2 + c s + k), (num, den) descending (6.2)."""
        return np.array([self.k]), np.array([self.m, self.c, self.k])

    def outer(self) -> LinearOuterLoop:
        """Inputs [r, G_coup, theta_m] -> theta_rm."""
        if self.mode == 'force':
            # theta_rm = r + theta_m / 2 - (1 / (2 Z)) integral G dt
            a = np.zeros((1, 1))
            b = np.array([[0.0, -1.0 / (2 * self.z), 0.0]])
            return LinearOuterLoop(a, b, np.array([[1.0]]), np.array([[1.0, 0.0, 0.5]]))
        aa, ba, ca, _ = tf_block(*self.g1())
        ab, bb, cb, _ = tf_block(*self.g1())
        n = aa.shape[0]
        a = np.zeros((2 * n, 2 * n))
        a[:n, :n] = aa
        a[:n, n:] = -ba @ cb          # input of G1a: X1 - G1b A0
        a[n:, n:] = ab
        a[n:, :n] = -bb @ ca          # input of G1b: A0 = X0 - B0
        b = np.zeros((2 * n, 3))
        b[:n, 1] = -ba[:, 0] / self.c_e
        b[:n, 2] = ba[:, 0]
        b[n:, 2] = bb[:, 0]
        c = np.zeros((1, 2 * n))
        c[0, :n] = ca[0]
        return LinearOuterLoop(a, b, c, np.array([[1.0, 0.0, 0.0]]))


WAVE_KEYS = MOTOR_KEYS | {'type', 'mode', 'm', 'k', 'c', 'z', 'c_factor', 'z_factor', 'c_e',
                          'model_payload', 'omega0', 'second_move_at', 'x1'}


@register('wave')
class WaveController(LinearController):
    """Wave-absorb or force-wave control; the launch wave is half the reference."""

    node_defaults = {'mode': 'force', 'a': 0.02, 'compensate_coupling': True, 'km': 'thesis'}

    def __init__(self, inner: MotorPD, config: WaveConfig) -> None:
        self.config = config
        super().__init__(inner, config.outer(), inner.config.dt)

    def reset(self, batch: int = 1) -> None:
        """Clear the waves and the second manoeuvre."""
        super().reset(batch)
        self._extra = np.zeros(batch)
        self._moved = False

    def reference_weights(self) -> Array:
        """Launch wave = X_trgt / 2 (6.6)."""
        return np.array([0.5, 0.0, 0.0, 0.0, 0.0])

    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """Launch plus returning wave; second manoeuvre when due."""
        cfg = self.config
        if cfg.x1 == 'tip_sensor':
            if meas.theta_t is None:
                raise ConfigError('x1: tip_sensor needs a tip measurement (offline only)',
                                  key='controller.x1')
            # feed X1 = theta_t through the G_coup input: theta_m - g/c_e = theta_t
            meas = replace(meas, g_coup=cfg.c_e * (meas.theta_m - meas.theta_t))
        if cfg.second_move_at > 0 and not self._moved and meas.t >= cfg.second_move_at:
            target = float(np.asarray(ref)[..., 0]) if np.ndim(ref) == 1 else ref[..., 0]
            x1 = meas.theta_m - meas.g_coup / cfg.c_e
            self._extra = self._extra + 0.5 * (target - x1)
            self._moved = True
        return super().motor_reference(meas, ref) + self._extra

    def status(self) -> dict[str, Any]:
        """Settings in use."""
        c = self.config
        return {'mode': c.mode, 'm': c.m, 'k': c.k, 'c': c.c, 'z': c.z}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'WaveController':
        """Build from a scenario controller mapping.

        Keys: motor PD keys, mode, m/k/c/z (rotational) or c_factor/z_factor (x sqrt(k m)),
        model_payload (kg) or omega0 (rad/s), c_e, second_move_at (s).
        """
        check_keys(cfg, WAVE_KEYS, set(), 'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        plat = context.platform
        mp = float(cfg.get('model_payload', context.payload))
        ell = plat.link.length
        nl = plat.nonlinear
        if 'omega0' in cfg:
            w0 = positive(cfg['omega0'], 'controller.omega0', context.source)
        elif nl is not None:
            w0 = math.sqrt(nl.alpha * nl.payload / mp)     # controller neglects nonlinearity
        else:
            w0 = plat.omega0(mp)
        try:
            m = float(cfg.get('m', mp * ell ** 2))
            k = float(cfg.get('k', m * w0 ** 2))
            c = float(cfg.get('c', float(cfg.get('c_factor', 1.0)) * math.sqrt(k * m)))
            z = float(cfg.get('z', float(cfg.get('z_factor', 1.0)) * math.sqrt(k * m)))
            c_e = float(cfg.get('c_e', k))
            wc = WaveConfig(str(cfg.get('mode', 'absorb')), m, k, c, z, c_e,
                            float(cfg.get('second_move_at', 0.0)),
                            str(cfg.get('x1', 'estimate')))
        except ConfigError as exc:
            raise ConfigError(str(exc), context.source) from None
        return cls(MotorPD(pd), wc)
