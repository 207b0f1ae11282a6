"""Robust strain-feedback outer loop, chapter 4 (Fig. 4.1-4.3, 4.16), and its analysis.

The outer loop (Fig. 4.2-4.3) closes on the coupling torque: with the motor loop M(s), the
beam G_t(s) = w0^2/(s^2 + w0^2) (2.40) and C(s) = G_coup/theta_t = c s^2/w0^2 (4.3),

    theta_t = Re M G_t / (1 + Re M G_t H C) theta_rt + ...                  (4.4)

i.e. theta_rm = Re(s) (theta_rt - H G_coup).  Ideal case (4.6)-(4.8): Re = 1/M = (1 + a s)^2,
H = -1/c gives theta_t = theta_rt for any payload.  Robust version (4.10)-(4.11):
Re = (1 + beta s)^2, H = -mu a^2/(beta^2 c_e), implemented as (4.32)
Re = (1 + beta s)^2/(1 + delta s)^2.  Closed loop (4.16)-(4.17), with c/c_e the stiffness
error and M1 = 1/((1 + a1 s)(1 + a2 s)) (4.20) the detuned motor loop:

    P(s) = (1 + a1 s)(1 + a2 s)(s^2 + w0^2)(1 + delta s)^2
           - mu (a/beta)^2 (c/c_e) (1 + beta s)^2 s^2.

Stable for beta >= a and mu in (0, 1) (4.19) when a1 = a2 = a and c_e = c; sufficient
Nyquist conditions for a spread motor pole pair: beta > (a1 + a2)/2 (4.26),
mu < a1 a2 / a^2 (4.29) (complex pair a_r +- j a_i: (4.30)-(4.31)); stiffness error:
mu' = mu c/c_e must stay in (0, 1) (4.33)-(4.35).

Variants: ``split`` (Fig. 4.16) computes the reference part Re1 theta_rt = theta_rt +
2 beta theta_rt' + beta^2 theta_rt'' from the analytic derivatives and keeps Re2 in the
feedback; the two-mass variant (4.41)-(4.42) uses Re' = (1 + beta' s)^2/(1 + delta' s)^3 in
the loop and the reference filter F = (1 + beta s)^2/(1 + beta' s)^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, register
from flexarm_core.control.linear import (combine, LinearController, LinearOuterLoop,
                                         poly_from_roots_factor, polymul, tf_block)
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError, UnstableError
from flexarm_core.validate import check_keys, in_range, positive


@dataclass(frozen=True)
class RobustConfig:
    """Robust outer-loop settings.

    Attributes
    ----------
    a : float
        Motor-loop time constant of M(s) (s), from the inner-loop gains.
    beta : float
        Lead time constant (s), beta >= a (4.19).
    mu : float
        Torque-feedback factor, 0 < mu < 1 (4.19).
    delta : float
        Implementation pole of (4.32) (s), 0 < delta < beta.
    c_e : float
        Estimated beam stiffness (N m/rad).
    split : bool
        Fig. 4.16: reference part from the analytic derivatives.
    two_mass : bool
        (4.41)-(4.42) variant with ``beta2`` (beta') and ``delta2`` (delta').
    """

    a: float
    beta: float
    mu: float
    delta: float
    c_e: float
    split: bool = True
    two_mass: bool = False
    beta2: float = 0.06
    delta2: float = 0.0048

    def __post_init__(self) -> None:
        positive(self.a, 'controller.a')
        positive(self.c_e, 'controller.c_e')
        in_range(self.mu, 'controller.mu', 0.0, 1.0, open_lo=True, open_hi=True)
        if self.beta < self.a * (1 - 1e-12):
            raise ConfigError(f'must be >= a = {self.a:.6g} s (4.19), got {self.beta:.6g}',
                              key='controller.beta')
        in_range(self.delta, 'controller.delta', 0.0, self.beta, open_lo=True, open_hi=True)
        if self.two_mass:
            positive(self.beta2, 'controller.beta2')
            in_range(self.delta2, 'controller.delta2', 0.0, self.beta2, open_lo=True,
                     open_hi=True)

    @property
    def k(self) -> float:
        """-H = mu a^2 / (beta^2 c_e) (N m)^-1 (4.11); beta' in the two-mass variant."""
        b = self.beta2 if self.two_mass else self.beta
        return self.mu * self.a ** 2 / (b ** 2 * self.c_e)

    def outer(self) -> LinearOuterLoop:
        """The continuous outer loop, inputs [r, G_coup, theta_m]."""
        if self.two_mass:
            num_fb = poly_from_roots_factor(self.beta2, 2)
            den = poly_from_roots_factor(self.delta2, 3)
            num_ref = np.array([1.0]) if self.split else poly_from_roots_factor(self.beta, 2)
        else:
            num_fb = poly_from_roots_factor(self.beta, 2)
            den = poly_from_roots_factor(self.delta, 2)
            num_ref = np.array([1.0]) if self.split else num_fb
        blocks = [(tf_block(num_fb, den), np.array([0.0, self.k, 0.0]))]
        if self.split and not self.two_mass:
            blocks.append((tf_block([1.0], [1.0]), np.array([1.0, 0.0, 0.0])))
        else:
            blocks.append((tf_block(num_ref, den), np.array([1.0, 0.0, 0.0])))
        return combine(blocks)

    def reference_weights(self) -> Array:
        """r: theta_rt, or (1 + beta s)^2 theta_rt from the derivatives when split."""
        if self.split:
            return np.array([1.0, 2 * self.beta, self.beta ** 2, 0.0, 0.0])
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0])


ROBUST_KEYS = MOTOR_KEYS | {'type', 'beta', 'mu', 'delta', 'c_e', 'c_error', 'split',
                            'two_mass', 'beta2', 'delta2'}


@register('robust')
class RobustController(LinearController):
    """Robust outer loop (4.10)-(4.11), (4.32) over the motor PD."""

    node_defaults = {'a': 0.02, 'beta': 0.026, 'mu': 0.6, 'compensate_coupling': True,
                     'km': 'thesis'}

    def __init__(self, inner: MotorPD, config: RobustConfig) -> None:
        self.config = config
        super().__init__(inner, config.outer(), inner.config.dt)

    def configure(self, config: RobustConfig) -> None:
        """Swap gains at the next sample (the controller states are kept)."""
        self.config = config
        self.set_outer(config.outer())

    def reference_weights(self) -> Array:
        """See :meth:`RobustConfig.reference_weights`."""
        return self.config.reference_weights()

    def status(self) -> dict[str, Any]:
        """Gains in use."""
        c = self.config
        return {'beta': c.beta, 'mu': c.mu, 'delta': c.delta, 'c_e': c.c_e, 'a': c.a}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'RobustController':
        """Build from a scenario controller mapping.

        Keys: motor PD keys, beta, mu, delta (s), c_e (N m/rad) or c_error, split,
        two_mass, beta2, delta2.
        """
        check_keys(cfg, ROBUST_KEYS, {'beta', 'mu'}, 'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        a = math.sqrt(context.platform.actuator.jm / (pd.kpm * pd.km))
        c = context.platform.link.stiffness
        if 'c_e' in cfg and 'c_error' in cfg:
            raise ConfigError('give c_e or c_error, not both', context.source, 'controller.c_e')
        c_e = float(cfg['c_e']) if 'c_e' in cfg else c * (1 + float(cfg.get('c_error', 0.0)))
        default_delta = 1e-4 if cfg.get('inner_loop', 'digital') == 'analog' else context.dt
        try:
            rc = RobustConfig(a=a, beta=float(cfg['beta']), mu=float(cfg['mu']),
                              delta=float(cfg.get('delta', default_delta)), c_e=c_e,
                              split=bool(cfg.get('split', True)),
                              two_mass=bool(cfg.get('two_mass', False)),
                              beta2=float(cfg.get('beta2', 0.06)),
                              delta2=float(cfg.get('delta2', 0.0048)))
        except ConfigError as exc:
            raise ConfigError(str(exc), context.source) from None
        return cls(MotorPD(pd), rc)


# ---------------------------------------------------------------------------------------
# analysis

def characteristic_polynomial(a1: float, a2: float, beta: float, mu: float, a: float,
                              omega0: float, c_ratio: float = 1.0, delta: float = 0.0
                              ) -> Array:
    """P(s) of the robust loop (descending powers), see the module docstring.

    ``c_ratio`` = c / c_e; ``delta`` = 0 gives (4.17) for a1 = a2 = a.
    """
    motor = polymul([a1, 1.0], [a2, 1.0])
    beam = np.array([1.0, 0.0, omega0 ** 2])
    filt = poly_from_roots_factor(delta, 2) if delta > 0 else np.array([1.0])
    left = polymul(motor, beam, filt)
    right = mu * (a / beta) ** 2 * c_ratio * polymul(poly_from_roots_factor(beta, 2),
                                                     [1.0, 0.0, 0.0])
    n = max(len(left), len(right))
    return np.pad(left, (n - len(left), 0)) - np.pad(right, (n - len(right), 0))


def closed_loop_poles(a1: float, a2: float, beta: float, mu: float, a: float, omega0: float,
                      c_ratio: float = 1.0, delta: float = 0.0) -> Array:
    """Roots of :func:`characteristic_polynomial` (rad/s)."""
    p = np.trim_zeros(characteristic_polynomial(a1, a2, beta, mu, a, omega0, c_ratio, delta),
                      'f')
    return np.roots(p)


def dominant_poles(poles: Array) -> Array:
    """The complex pair (or real pole) closest to the imaginary axis."""
    p = np.asarray(poles)
    return p[np.argsort(-p.real)][:2]


def routh_conditions(a: float, beta: float, mu: float, omega0: float) -> dict[str, bool]:
    """Conditions (4.18a)-(4.18e) for (4.17) (a1 = a2 = a, c_e = c, delta = 0)."""
    r = a / beta
    w2 = omega0 ** 2
    return {
        '(4.18a) mu < 1': mu < 1,
        '(4.18b) mu < beta/a': mu < beta / a,
        '(4.18c) mu < beta^2/a^2 + beta^2 w0^2': mu < (beta / a) ** 2 + beta ** 2 * w2,
        '(4.18d)': a ** 2 * w2 * mu * (1 - r) + (1 - mu * r) * (1 - mu * r ** 2) > 0,
        '(4.18e)': (beta ** 2 * w2 + beta / a - mu) * r ** 2 * (1 - r) > 0 or beta == a,
    }


def routh_stable(poly: Array) -> bool:
    """Routh-Hurwitz test of a real polynomial (descending powers): all roots in Re < 0."""
    p = np.trim_zeros(np.asarray(poly, dtype=float), 'f')
    if p[0] < 0:
        p = -p
    n = len(p)
    if np.any(p <= 0):
        return False
    rows = [p[0::2].copy(), p[1::2].copy()]
    width = len(rows[0])
    rows[1] = np.pad(rows[1], (0, width - len(rows[1])))
    for _ in range(n - 2):
        r1, r2 = rows[-2], rows[-1]
        if r2[0] == 0:
            return False
        new = np.zeros(width)
        for j in range(width - 1):
            new[j] = (r2[0] * r1[j + 1] - r1[0] * r2[j + 1]) / r2[0]
        rows.append(new)
    return all(r[0] > 0 for r in rows)


def nyquist_conditions(a: float, beta: float, mu: float, a1: complex, a2: complex
                       ) -> dict[str, bool]:
    """Sufficient conditions (4.26) and (4.29), or (4.30)-(4.31) for a complex pair."""
    if abs(np.imag(a1)) > 0:
        ar, ai = float(np.real(a1)), float(abs(np.imag(a1)))
        return {'(4.30) beta > a_r': beta > ar,
                '(4.31) mu < (a_r^2 + a_i^2)/a^2': mu < (ar ** 2 + ai ** 2) / a ** 2}
    a1f, a2f = float(np.real(a1)), float(np.real(a2))
    return {'(4.26) beta > (a1 + a2)/2': beta > (a1f + a2f) / 2,
            '(4.29) mu < a1 a2/a^2': mu < a1f * a2f / a ** 2}


def motor_time_constants(jm: float, nu: float, km: float, kpm: float, kvm: float
                         ) -> tuple[complex, complex]:
    """(a1, a2) of M1(s) = 1/((1 + a1 s)(1 + a2 s)) for the PD gains and friction nu."""
    # Jm/(Kpm Km) s^2 + (nu + Kvm Km)/(Kpm Km) s + 1 = (1 + a1 s)(1 + a2 s)
    prod = jm / (kpm * km)
    total = (nu + kvm * km) / (kpm * km)
    disc = total ** 2 - 4 * prod
    root = np.sqrt(complex(disc))
    a1, a2 = (total + root) / 2, (total - root) / 2
    if disc >= 0:
        return complex(a1.real), complex(a2.real)
    return a1, a2


@dataclass(frozen=True)
class RobustDesign:
    """A (beta, mu) design with its margins.

    Attributes
    ----------
    beta, mu : float
    margins : dict
        ``beta_min`` (largest lower bound), ``mu_max`` (smallest upper bound), the worst
        closed-loop real part over the checked set (rad/s), and the conditions checked.
    """

    beta: float
    mu: float
    a: float
    margins: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {'beta': self.beta, 'mu': self.mu, 'a': self.a, **self.margins}


def check_robust(beta: float, mu: float, a: float, omegas: Array, c_ratios: Array,
                 motor_pairs: list[tuple[complex, complex]], delta: float = 0.0
                 ) -> dict[str, Any]:
    """Check every stability condition over the given sets; raise naming the first failure.

    Raises
    ------
    UnstableError
    """
    if beta < a:
        raise UnstableError('(4.19) beta >= a', f'beta = {beta:g} s < a = {a:g} s')
    if not 0 < mu < 1:
        raise UnstableError('(4.19) mu in (0, 1)', f'mu = {mu:g}')
    mu_eff = mu * float(np.max(c_ratios))
    if mu_eff >= 1:
        raise UnstableError('(4.33)-(4.35) mu c/c_e < 1',
                            f'mu c/c_e = {mu_eff:.4g} >= 1 at the largest stiffness error')
    for a1, a2 in motor_pairs:
        for name, ok in nyquist_conditions(a, beta, mu_eff, a1, a2).items():
            if not ok:
                raise UnstableError(name, f'fails for motor poles a1 = {a1:.4g}, '
                                    f'a2 = {a2:.4g} s (beta = {beta:g}, mu c/c_e = {mu_eff:g})')
    worst = -math.inf
    for w0 in omegas:
        for cr in c_ratios:
            for a1, a2 in motor_pairs:
                poles = closed_loop_poles(float(np.real(a1)) if not np.imag(a1) else a1,
                                          float(np.real(a2)) if not np.imag(a2) else a2,
                                          beta, mu, a, w0, cr, delta)
                re = float(np.max(poles.real))
                worst = max(worst, re)
                if re >= 0:
                    raise UnstableError('closed-loop poles', f'pole with Re = {re:.4g} rad/s at '
                                        f'w0 = {w0:.4g} rad/s, c/c_e = {cr:.4g}')
    return {'worst_real_part': worst, 'mu_effective_max': mu_eff}


def design_robust(a: float, omega_range: tuple[float, float], c_error: float,
                  motor_pairs: list[tuple[complex, complex]], delta: float = 0.0,
                  mu_margin: float = 0.98) -> RobustDesign:
    """Design (beta, mu) for a payload range, a stiffness error and a motor pole spread.

    Lower bound on beta: max(a, (4.26)/(4.30) over the motor pairs); upper bound on mu:
    min(1, (4.29)/(4.31)) / max(c/c_e) so that mu c/c_e < 1 for c_e within +-c_error of c
    (4.33)-(4.35).  Starting from beta = 1.02 x its bound and mu = mu_margin x its bound,
    beta is raised and mu lowered in steps until the closed-loop poles are stable over the
    payload range, the stiffness errors and the motor pairs (with the (4.32) pole delta).

    Raises
    ------
    UnstableError
        If no stable design exists on the set, naming the violated condition.
    """
    in_range(c_error, 'c_error', 0.0, 1.0, open_hi=True)
    beta_min = a
    mu_max = 1.0
    for a1, a2 in motor_pairs:
        if abs(np.imag(a1)) > 0:
            beta_min = max(beta_min, float(np.real(a1)))
            mu_max = min(mu_max, float(abs(a1) ** 2) / a ** 2)
        else:
            beta_min = max(beta_min, (float(np.real(a1)) + float(np.real(a2))) / 2)
            mu_max = min(mu_max, float(np.real(a1) * np.real(a2)) / a ** 2)
    c_ratios = np.array([1 / (1 + c_error), 1.0, 1 / (1 - c_error)])
    mu_bound = mu_max / float(np.max(c_ratios))
    omegas = np.linspace(omega_range[0], omega_range[1], 9)
    last: UnstableError | None = None
    for bf in (1.02, 1.05, 1.1, 1.2, 1.35, 1.5, 1.75, 2.0):
        for mf in np.linspace(mu_margin, 0.3, 15):
            beta, mu = bf * beta_min, mf * mu_bound
            try:
                margins = check_robust(beta, mu, a, omegas, c_ratios, motor_pairs, delta)
            except UnstableError as exc:
                last = exc
                continue
            margins.update({'beta_min': beta_min, 'mu_max': mu_bound, 'c_error': c_error})
            return RobustDesign(beta, mu, a, margins)
    assert last is not None
    raise last
