"""Motor inner loop: PD with the derivative on the feedback (Fig. 3.2), eq. (3.2)-(3.4), (3.14).

With motor-side angle theta_hat = nr theta (2.2), the loop V = Kpm (theta_hat_r - theta_hat) -
Kvm theta_hat' closed on (2.7) gives (3.2):

    theta_m / theta_rm = 1 / ((Jm/(Kpm Km)) s^2 + ((nu + Kvm Km)/(Kpm Km)) s + 1),

critically damped M(s) = 1/(a s + 1)^2 (3.3) for Kpm = Jm/(a^2 Km), Kvm = 2 a Kpm - nu/Km
(3.4).  Gains are in the thesis' units (V/rad and V s/rad of motor-side angle); in link-side
angles the law reads V = nr (Kpm (theta_rm - theta_m) - Kvm theta_m').
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Measurement, register
from flexarm_core.control.linear import LinearController, passthrough
from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.platforms import Actuator
from flexarm_core.validate import as_float, check_keys, non_negative, positive


@dataclass(frozen=True)
class MotorGains:
    """PD gains in thesis units and the time constant they imply.

    Attributes
    ----------
    kpm : float
        Proportional gain (V/rad, motor side).
    kvm : float
        Derivative gain (V s/rad, motor side).
    a : float
        Time constant of M(s) = 1/(a s + 1)^2 when critically damped (s).
    """

    kpm: float
    kvm: float
    a: float = float('nan')


def gains_from_a(jm: float, nu: float, km: float, a: float) -> MotorGains:
    """Gains for M(s) = 1/(a s + 1)^2, eq. (3.4).

    Parameters
    ----------
    jm, nu : float
        Motor-side inertia (kg m^2) and viscous friction (N m s).
    km : float
        Motor constant (N m/V).
    a : float
        Desired double time constant (s).

    Raises
    ------
    InfeasibleError
        If Kvm would be negative (a too small for the friction).
    """
    a = positive(a, 'a')
    kpm = jm / (a ** 2 * km)
    kvm = 2.0 * a * kpm - nu / km
    if kvm < 0:
        raise InfeasibleError('(3.4b) Kvm >= 0', f'a = {a:g} s gives Kvm = {kvm:g} < 0; '
                              f'need a <= 2 Jm / nu = {2 * jm / nu:g} s')
    return MotorGains(kpm, kvm, a)


def gains_from_budget(jm: float, nu: float, km: float, nr: float, stiffness: float,
                      vp: float, dtheta: float) -> MotorGains:
    """Gains from the command budget, eq. (3.13)-(3.14).

    Kpm = Vp/dtheta - c/(Km nr), Kvm = 2 sqrt(Jm Kpm / Km) - nu/Km, and the implied
    a = sqrt(Jm / (Kpm Km)).

    Parameters
    ----------
    stiffness : float
        Beam stiffness c (N m/rad).
    vp : float
        Voltage allotted to the perturbation (V).
    dtheta : float
        Largest motor-angle perturbation to reject (rad).
    """
    vp = positive(vp, 'vp')
    dtheta = positive(dtheta, 'dtheta')
    kpm = vp / dtheta - stiffness / (km * nr)
    if kpm <= 0:
        raise InfeasibleError('(3.14a) Kpm > 0', f'Vp/dtheta = {vp / dtheta:g} must exceed '
                              f'c/(Km nr) = {stiffness / (km * nr):g}')
    kvm = 2.0 * math.sqrt(jm * kpm / km) - nu / km
    return MotorGains(kpm, kvm, math.sqrt(jm / (kpm * km)))


@dataclass(frozen=True)
class MotorPDConfig:
    """Inner-loop settings.

    Attributes
    ----------
    kpm, kvm : float
        Gains (thesis units).
    nr : float
        Gear ratio.
    km : float
        Motor constant the compensation (2.4) divides by (N m/V).
    compensate_coupling : bool
        Add V_coup = G_coup / (Km nr) (2.4).
    coulomb : float
        Coulomb torque estimate for (2.3) (N m motor side), 0 = off.
    dt : float
        Sample time (s) of the digital loop.
    """

    kpm: float
    kvm: float
    nr: float
    km: float
    dt: float
    compensate_coupling: bool = False
    coulomb: float = 0.0

    def __post_init__(self) -> None:
        positive(self.kpm, 'controller.kpm')
        non_negative(self.kvm, 'controller.kvm')
        positive(self.nr, 'nr')
        positive(self.km, 'controller.km')
        positive(self.dt, 'sample_time')
        non_negative(self.coulomb, 'controller.coulomb')


class MotorPD:
    """Digital PD inner loop; velocity by backward difference of the encoder angle."""

    def __init__(self, config: MotorPDConfig) -> None:
        self.config = config
        self._prev: Array | None = None

    def reset(self, batch: int = 1) -> None:
        """Forget the previous sample."""
        self._prev = None

    def configure(self, config: MotorPDConfig) -> None:
        """Swap the settings; takes effect at the next sample."""
        self.config = config

    def feedforward(self, meas: Measurement, omega: Array) -> Array:
        """Compensation terms (2.3) and (2.4) (V)."""
        cfg = self.config
        if cfg.compensate_coupling:
            v = meas.g_coup / (cfg.km * cfg.nr)
        else:
            v = np.zeros_like(meas.theta_m)
        if cfg.coulomb > 0:
            v = v + cfg.coulomb / cfg.km * np.sign(omega)
        return v

    def command(self, theta_rm: Array, meas: Measurement) -> Array:
        """V = nr (Kpm (theta_rm - theta_m) - Kvm theta_m') + compensation, shape (B,)."""
        cfg = self.config
        th = meas.theta_m
        omega = np.zeros_like(th) if self._prev is None else (th - self._prev) / cfg.dt
        self._prev = th
        v = cfg.nr * (cfg.kpm * (theta_rm - th) - cfg.kvm * omega)
        return v + self.feedforward(meas, omega)


def motor_pd_from_config(cfg: dict[str, Any], act: Actuator, dt: float,
                         source: str | None = None, stiffness: float = 0.0) -> MotorPDConfig:
    """Inner-loop config from ``a`` or (``kpm``, ``kvm``) or (``vp``, ``dtheta``).

    ``km`` is ``'platform'`` (default), ``'thesis'`` or a number; it is the motor constant
    the tuning formulas and the compensation use (the plant always uses the platform's).
    """
    km_sel = cfg.get('km', 'platform')
    if km_sel == 'platform':
        km = act.km
    elif km_sel == 'thesis':
        km = act.km_thesis
    else:
        km = positive(km_sel, 'controller.km', source)
    given = [k for k in ('a', 'kpm', 'vp') if k in cfg]
    if len(given) != 1:
        raise ConfigError('give exactly one of a, (kpm, kvm) or (vp, dtheta)', source,
                          'controller.a')
    if 'a' in cfg:
        g = gains_from_a(act.jm, act.nu, km, as_float(cfg['a'], 'controller.a', source))
    elif 'kpm' in cfg:
        if 'kvm' not in cfg:
            raise ConfigError('missing required key (with kpm)', source, 'controller.kvm')
        g = MotorGains(as_float(cfg['kpm'], 'controller.kpm', source),
                       as_float(cfg['kvm'], 'controller.kvm', source))
    else:
        if 'dtheta' not in cfg:
            raise ConfigError('missing required key (with vp)', source, 'controller.dtheta')
        g = gains_from_budget(act.jm, act.nu, km, act.nr, stiffness,
                              as_float(cfg['vp'], 'controller.vp', source),
                              as_float(cfg['dtheta'], 'controller.dtheta', source))
    return MotorPDConfig(kpm=g.kpm, kvm=g.kvm, nr=act.nr, km=km, dt=dt,
                         compensate_coupling=bool(cfg.get('compensate_coupling', False)),
                         coulomb=float(cfg.get('coulomb', 0.0)))


MOTOR_KEYS = {'a', 'kpm', 'kvm', 'vp', 'dtheta', 'km', 'compensate_coupling', 'coulomb',
              'inner_loop'}


@register('motor_pd')
class MotorPDController(LinearController):
    """The motor inner loop alone: theta_rm = tip reference (no outer loop)."""

    node_defaults = {'a': 0.02, 'compensate_coupling': True, 'km': 'thesis'}

    feedforward_only = True

    def __init__(self, inner: MotorPD) -> None:
        super().__init__(inner, passthrough(), inner.config.dt)

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'MotorPDController':
        """Build from a scenario ``controller`` mapping (keys of :data:`MOTOR_KEYS`)."""
        check_keys(cfg, MOTOR_KEYS | {'type'}, set(), 'controller', context.source)
        inner = MotorPD(motor_pd_from_config(cfg, context.platform.actuator, context.dt,
                                             context.source, context.platform.link.stiffness))
        return cls(inner)
