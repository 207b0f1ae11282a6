"""Large-deflection model of a very flexible arm, section 2.5, eq. (2.58)-(2.67).

Massless link, point payload m.  With d = theta_t - theta_m:

    theta_t'' + xi v + alpha d / cos^2(gamma d) + beta d^3 / cos^2(gamma d) = 0   (2.67)

where alpha, beta are (2.64)'s stiffness coefficients divided by m l^2 (2.65) and the tip
radius is rho_t = l cos(gamma d) (2.66).  ``v`` is the absolute tip velocity theta_t'
(external friction, as (2.63) prints it) or the relative velocity d' (internal dissipation
of the beam), selected by ``damping_mode`` (THESIS-NOTES: the relative reading reproduces
chapter 6).  (2.67) is the payload's equation of motion with inertia m l^2, so the torque
the beam transmits to it (the coupling torque at the root of a massless beam) is the whole
torque of (2.67) on the payload:

    G_coup = -m l^2 (alpha d + beta d^3) / cos^2(gamma d)           (absolute damping)
    G_coup = -m l^2 ((alpha d + beta d^3) / cos^2(gamma d) + xi d')   (relative damping)

i.e. G_coup = m l^2 theta_t'' (+ m l^2 xi theta_t' for the external, absolute damping).  With
this reading the integral of G_coup over a rest-to-rest move is zero (momentum balance),
which is what makes the force waves of chapter 6 exact (THESIS-NOTES).

and the motor obeys J theta_m'' = Km nr V + tau_d - nu theta_m' - G_coup (section 2.2).
With beta = gamma = 0 this is the linear model (2.63) with w0^2 = alpha.
Parameters identified for the mass m0 scale to another payload m as alpha m0 / m.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm_core.errors import ConfigError
from flexarm_core.models.base import Array, rk4_stepper, Stepper
from flexarm_core.platforms import Platform
from flexarm_core.validate import non_negative, positive


@dataclass(frozen=True)
class NonlinearModel:
    """Nonlinear plant (2.67) with the motor; states ``[theta_m, theta_t, w_m, w_t]``.

    Attributes
    ----------
    alpha, beta, xi, gamma : float
        Model constants for the actual payload (1/s^2, 1/(s^2 rad^2), 1/s, -).
    payload, length : float
        m (kg), l (m).
    j_hub, nu_hub, torque_gain : float
        Link-side motor inertia (kg m^2), friction (N m s), Km nr (N m / V).
    damping_mode : str
        ``'absolute'`` or ``'relative'``.
    substeps : int
        RK4 substeps per sample in :meth:`stepper`.
    """

    alpha: float
    beta: float
    xi: float
    gamma: float
    payload: float
    length: float
    j_hub: float
    nu_hub: float
    torque_gain: float
    damping_mode: str = 'relative'
    substeps: int = 8
    name: str = 'nonlinear'
    n_states: int = 4
    output_names: tuple[str, ...] = ('theta_m', 'theta_t', 'g_coup', 'omega_m', 'omega_t',
                                     'rho_t')
    info: dict[str, Any] = field(default_factory=dict)

    def _parts(self, x: Array) -> tuple[Array, Array, Array]:
        d = x[..., 1] - x[..., 0]
        cos2 = np.cos(self.gamma * d) ** 2
        elastic = self.alpha * d + self.beta * d ** 3
        if self.damping_mode == 'relative':
            vel = x[..., 3] - x[..., 2]
        else:
            vel = x[..., 3]
        acc_t = -(self.xi * vel + elastic / cos2)
        ml2 = self.payload * self.length ** 2
        if self.damping_mode == 'relative':
            g = -ml2 * (elastic / cos2 + self.xi * vel)
        else:
            g = -ml2 * elastic / cos2
        return acc_t, g, cos2

    def f(self, t: float, x: Array, u: Array) -> Array:
        """Return dx/dt for ``x: (..., 4)``, ``u: (..., 2)``."""
        acc_t, g, _ = self._parts(x)
        acc_m = (self.torque_gain * u[..., 0] + u[..., 1] - self.nu_hub * x[..., 2]
                 - g) / self.j_hub
        return np.stack([x[..., 2], x[..., 3], acc_m, acc_t], axis=-1)

    def output(self, x: Array, u: Array) -> Array:
        """Outputs ``(..., 6)``: the standard five and the tip radius rho_t (m) (2.66)."""
        _, g, cos2 = self._parts(x)
        rho_t = self.length * np.sqrt(cos2)
        return np.stack([x[..., 0], x[..., 1], g, x[..., 2], x[..., 3], rho_t], axis=-1)

    def initial_state(self, theta_m: float = 0.0, theta_t: float | None = None) -> Array:
        """Rest state with the given angles (rad)."""
        tt = theta_m if theta_t is None else theta_t
        return np.array([theta_m, tt, 0.0, 0.0])

    def stepper(self, dt: float) -> Stepper:
        """RK4 with :attr:`substeps` substeps per sample, input held."""
        return rk4_stepper(self.f, dt, self.substeps)


def nonlinear_model(platform: Platform, payload: float | None = None,
                    damping_mode: str = 'relative', substeps: int = 8,
                    alpha: float | None = None, beta: float | None = None,
                    xi: float | None = None, gamma: float | None = None) -> NonlinearModel:
    """Build (2.67) for a platform with identified parameters (Table 2.6).

    Overrides ``alpha``... apply to the identified (payload m0) values before scaling.
    """
    nl = platform.nonlinear
    if nl is None:
        raise ConfigError(f'platform {platform.name!r} has no nonlinear parameters '
                          '(Table 2.6 gives them for glass_fibre)', key='model.type')
    if damping_mode not in ('absolute', 'relative'):
        raise ConfigError(f"must be 'absolute' or 'relative', got {damping_mode!r}",
                          key='model.damping_mode')
    if int(substeps) != substeps or substeps < 1:
        raise ConfigError(f'must be an integer >= 1, got {substeps!r}', key='model.substeps')
    m = platform.payload.nominal if payload is None else positive(payload, 'payload')
    a0 = nl.alpha if alpha is None else positive(alpha, 'model.alpha')
    b0 = nl.beta if beta is None else non_negative(beta, 'model.beta')
    x0 = nl.xi if xi is None else non_negative(xi, 'model.xi')
    g0 = nl.gamma if gamma is None else non_negative(gamma, 'model.gamma')
    scale = nl.payload / m
    act = platform.actuator
    return NonlinearModel(alpha=a0 * scale, beta=b0 * scale, xi=x0, gamma=g0, payload=m,
                          length=platform.link.length, j_hub=act.j_link, nu_hub=act.nu_link,
                          torque_gain=act.torque_gain, damping_mode=damping_mode,
                          substeps=int(substeps),
                          info={'payload': m, 'omega0': float(np.sqrt(a0 * scale)),
                                'stiffness': a0 * scale * m * platform.link.length ** 2})


@dataclass(frozen=True)
class NonlinearChainModel:
    """(2.67) behind a linear element: the correction of section 6.5.1.

    motor (J, nu) --k_a-- inertia J_a (angle theta_a) --nonlinear beam (2.67)-- payload.
    States ``[theta_m, theta_a, theta_t, w_m, w_a, w_t]``.  The coupling torque output is the
    torque at the actuator interface, k_a (theta_m - theta_a), so the tip estimate
    theta_m - G/k_a of a wave controller with c_e = k_a is the far end of the linear element
    (X1), as the thesis' correction needs.
    """

    beam: NonlinearModel
    k_a: float
    j_a: float
    name: str = 'nonlinear_chain'
    n_states: int = 6
    output_names: tuple[str, ...] = ('theta_m', 'theta_t', 'g_coup', 'omega_m', 'omega_t',
                                     'theta_a')
    info: dict[str, Any] = field(default_factory=dict)

    def _beam_torque(self, x: Array) -> Array:
        # the beam sees theta_a as its root: reuse (2.67) with theta_m -> theta_a
        xb = np.stack([x[..., 1], x[..., 2], x[..., 4], x[..., 5]], axis=-1)
        acc_t, g, _ = self.beam._parts(xb)
        return acc_t, g

    def f(self, t: float, x: Array, u: Array) -> Array:
        """dx/dt for ``x: (..., 6)``, ``u: (..., 2)``."""
        b = self.beam
        acc_t, g_beam = self._beam_torque(x)
        spring = self.k_a * (x[..., 0] - x[..., 1])
        acc_m = (b.torque_gain * u[..., 0] + u[..., 1] - b.nu_hub * x[..., 3] - spring) / b.j_hub
        acc_a = (spring - g_beam) / self.j_a
        return np.stack([x[..., 3], x[..., 4], x[..., 5], acc_m, acc_a, acc_t], axis=-1)

    def output(self, x: Array, u: Array) -> Array:
        """Standard outputs, G = k_a (theta_m - theta_a), and theta_a."""
        spring = self.k_a * (x[..., 0] - x[..., 1])
        return np.stack([x[..., 0], x[..., 2], spring, x[..., 3], x[..., 5], x[..., 1]],
                        axis=-1)

    def initial_state(self, theta_m: float = 0.0, theta_t: float | None = None) -> Array:
        """Rest state (the linear element and the beam undeflected)."""
        tt = theta_m if theta_t is None else theta_t
        return np.array([theta_m, theta_m, tt, 0.0, 0.0, 0.0])

    def stepper(self, dt: float) -> Stepper:
        """RK4 with the beam's substeps."""
        return rk4_stepper(self.f, dt, self.beam.substeps)


def nonlinear_chain_model(platform: Platform, payload: float | None = None,
                          damping_mode: str = 'relative', substeps: int = 8,
                          k_a: float | None = None, j_a: float | None = None
                          ) -> NonlinearChainModel:
    """The nonlinear arm behind a linear element (default: J_a = m l^2, k_a = J_a alpha)."""
    beam = nonlinear_model(platform, payload, damping_mode, substeps)
    ja = beam.payload * beam.length ** 2 if j_a is None else positive(j_a, 'model.j_a')
    ka = ja * beam.alpha if k_a is None else positive(k_a, 'model.k_a')
    return NonlinearChainModel(beam, ka, ja, info={'payload': beam.payload, 'k_a': ka,
                                                   'j_a': ja})
