"""PD and PID outer loops on the estimated tip angle, the baselines of chapter 4.

(4.36) prints theta_rm = Kpe (theta_rt - G_coup/c_e) - Kve/c_e dG_coup/dt, which is not a
tip-position loop (at rest theta_m = Kpe theta_rt, so the DC gain is Kpe = 0.85, not 1) and
probably lost terms in the text dump.  flexarm reconstructs it as a PD on the tip error
e = theta_rt - theta_te with theta_te = theta_m - G_coup/c_e (2.68) and the reference fed
forward (unit DC gain through M(s)) and the derivative on the tip estimate only, as the
printed law takes it on the measured torque:

    PD  (4.36):  theta_rm = theta_rt + Kpe e - Kve theta_te'
    PID (4.37):  theta_rm = theta_rt + Kp e - Kv theta_te' + Ki integral(e)

with the derivative realised as Kve s / (1 + tau s) (tau small, default the sample time).
This is also the PD of chapter 5: with the gains of Table 5.6 it gives Mp = 0 and the same
settling time for every payload of the carbon rig (tested), which the other readings do not.
Closed on the single-mass model with exact parameters,

    PD:  (s^2 + w0^2)(1 + a s)^2 + w0^2 (Kpe + Kve s) = 0
    PID: s (s^2 + w0^2)(1 + a s)^2 + w0^2 (Kv s^2 + Kp s + Ki) = 0

and :func:`tune_pd`/:func:`tune_pid` apply the thesis' rule: place the dominant pair on the
robust scheme's dominant poles at the nominal payload (PID: and a real pole at the same
real part).

``form: printed`` runs the laws exactly as printed, for comparison with the thesis' own
gains (Kpe = 0.85, Kve = -0.025; Kp = 1.033, Kv = -0.004, Ki = 31.022):

    (4.36)  theta_rm = Kpe (theta_rt - G_coup/c_e) - Kve/c_e dG_coup/dt
    (4.37)  theta_rm = Kp (theta_rt - G_coup/c_e) - Kv/c_e dG_coup/dt - Ki/c_e integral(G_coup)

closed on the single-mass model: (1 + a s)^2 (s^2 + w0^2) + Kv s^3 + Kp s^2 + Ki s = 0
(:func:`printed_characteristic`), DC gain theta_t/theta_rt = Kp.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm_core.control.base import register
from flexarm_core.control.linear import combine, LinearController, LinearOuterLoop, tf_block
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError
from flexarm_core.validate import as_float, non_negative, positive


@dataclass(frozen=True)
class PidConfig:
    """Gains of the tip-error PD/PID (thesis sign conventions aside, see module doc).

    Attributes
    ----------
    kp, kv, ki : float
        Proportional (-), derivative (s) and integral (1/s) gains; ki = 0 gives the PD.
    c_e : float
        Stiffness used by the tip estimate (2.68) (N m/rad).
    tau : float
        Derivative filter time constant (s).
    form : str
        ``'tip'`` (the reconstruction on the tip error, default) or ``'printed'`` ((4.36)
        and (4.37) as printed).
    """

    kp: float
    kv: float
    ki: float
    c_e: float
    tau: float
    form: str = 'tip'

    def __post_init__(self) -> None:
        as_float(self.kp, 'controller.kp')
        as_float(self.kv, 'controller.kv')
        non_negative(self.ki, 'controller.ki')
        positive(self.c_e, 'controller.c_e')
        positive(self.tau, 'controller.tau')
        if self.form not in ('tip', 'printed'):
            raise ConfigError(f"must be 'tip' or 'printed', got {self.form!r}",
                              key='controller.form')

    def outer(self) -> LinearOuterLoop:
        """Inputs [r, G_coup, theta_m]; e = r - theta_m + G_coup / c_e."""
        if self.form == 'printed':
            g = np.array([0.0, -1.0 / self.c_e, 0.0])          # -G_coup / c_e
            blocks = [(tf_block([1.0], [1.0]), self.kp * (np.array([1.0, 0.0, 0.0]) + g))]
            if self.kv:
                blocks.append((tf_block([self.kv, 0.0], [self.tau, 1.0]), g))
            if self.ki:
                blocks.append((tf_block([self.ki], [1.0, 0.0]), g))
            return combine(blocks)
        e = np.array([1.0, 1.0 / self.c_e, -1.0])
        blocks = [(tf_block([1.0], [1.0]), np.array([1.0, 0.0, 0.0]) + self.kp * e)]
        if self.kv:
            # -Kv d/dt theta_te = Kv s (G_coup / c_e - theta_m)
            te = np.array([0.0, 1.0 / self.c_e, -1.0])
            blocks.append((tf_block([self.kv, 0.0], [self.tau, 1.0]), te))
        if self.ki:
            blocks.append((tf_block([self.ki], [1.0, 0.0]), e))
        return combine(blocks)


@register('pid')
class PidController(LinearController):
    """PD (ki = 0) or PID on the estimated tip angle (4.36)-(4.37), reconstructed."""

    node_defaults = {'a': 0.02, 'kp': -0.7963, 'kv': 0.07447, 'ki': 0.0, 'tau': 0.05,
                     'form': 'tip', 'compensate_coupling': True, 'km': 'thesis'}
    # tau at 0.05 s: at the sample time the thesis' gauge noise drives the PD of Table 5.6 to
    # the 2 V limit at rest (test_controllers_at_rest)
    tunable = ('tau', 'form')
    sample_time_keys = ('tau',)

    def __init__(self, inner: MotorPD, config: PidConfig) -> None:
        self.config = config
        super().__init__(inner, config.outer(), inner.config.dt)

    def configure(self, config: PidConfig) -> None:
        """Swap gains at the next sample."""
        self.config = config
        self.set_outer(config.outer())

    def status(self) -> dict[str, Any]:
        """Gains in use."""
        c = self.config
        return {'kp': c.kp, 'kv': c.kv, 'ki': c.ki, 'c_e': c.c_e, 'form': c.form}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'PidController':
        """Keys: motor PD keys, kp, kv, ki, c_e (N m/rad), tau (s)."""
        from flexarm_core.validate import check_keys
        check_keys(cfg, MOTOR_KEYS | {'type', 'kp', 'kv', 'ki', 'c_e', 'tau', 'form'}, {'kp'},
                   'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        try:
            pc = PidConfig(float(cfg['kp']), float(cfg.get('kv', 0.0)),
                           float(cfg.get('ki', 0.0)),
                           float(cfg.get('c_e', context.platform.link.stiffness)),
                           float(cfg.get('tau', context.dt)), str(cfg.get('form', 'tip')))
        except ConfigError as exc:
            raise ConfigError(str(exc), context.source) from None
        return cls(MotorPD(pd), pc)


def _base_poly(a: float, omega0: float) -> np.ndarray:
    """(s^2 + w0^2)(1 + a s)^2 / w0^2, descending powers."""
    return np.convolve([1.0, 0.0, omega0 ** 2], [a * a, 2 * a, 1.0]) / omega0 ** 2


def pd_characteristic(kp: float, kv: float, a: float, omega0: float) -> np.ndarray:
    """PD closed-loop polynomial (ideal derivative), descending powers."""
    p = _base_poly(a, omega0).copy()
    p[-1] += kp
    p[-2] += kv
    return p


def pid_characteristic(kp: float, kv: float, ki: float, a: float, omega0: float
                       ) -> np.ndarray:
    """PID closed-loop polynomial (ideal derivative), descending powers."""
    p = np.concatenate([_base_poly(a, omega0), [0.0]])
    p[-1] += ki
    p[-2] += kp
    p[-3] += kv
    return p


def printed_characteristic(kp: float, kv: float, ki: float, a: float, omega0: float
                           ) -> np.ndarray:
    """(1 + a s)^2 (s^2 + w0^2) + Kv s^3 + Kp s^2 + Ki s: (4.36)/(4.37) as printed, closed.

    Descending powers; ``ki = 0`` is the PD (4.36).  Ideal derivative, exact stiffness.
    """
    p = np.convolve([1.0, 0.0, omega0 ** 2], [a * a, 2 * a, 1.0])
    p[1:] += np.array([kv, kp, ki, 0.0])
    return p


def tune_pd(a: float, omega0: float, target: complex) -> tuple[float, float]:
    """(Kpe, Kve) placing a closed-loop pair at ``target`` (rad/s)."""
    s = complex(target)
    if s.imag == 0:
        raise ConfigError('the target must be a complex pole', key='target')
    r = np.polyval(_base_poly(a, omega0), s)
    # Kp + Kv s = -r
    kv = -r.imag / s.imag
    kp = -r.real - kv * s.real
    return float(kp), float(kv)


def tune_pid(a: float, omega0: float, target: complex, real_pole: float | None = None
             ) -> tuple[float, float, float]:
    """(Kp, Kv, Ki) placing a pair at ``target`` and a real pole (default Re(target))."""
    s = complex(target)
    p3 = s.real if real_pole is None else real_pole
    base = np.concatenate([_base_poly(a, omega0), [0.0]])
    rows, rhs = [], []
    r = np.polyval(base, s)
    # Kv s^2 + Kp s + Ki = -base(s)
    rows.append([(s ** 2).real, s.real, 1.0])
    rhs.append(-r.real)
    rows.append([(s ** 2).imag, s.imag, 0.0])
    rhs.append(-r.imag)
    rows.append([p3 ** 2, p3, 1.0])
    rhs.append(-np.polyval(base, p3))
    kv, kp, ki = np.linalg.solve(np.array(rows), np.array(rhs))
    return float(kp), float(kv), float(ki)


def tune_closest(kind: str, a: float, omega0: float, target: complex,
                 min_decay: float = 1.0) -> tuple[float, ...]:
    """Gains putting the loop's dominant pair *as close as possible* to ``target``.

    The thesis' rule for (4.36)-(4.37).  Exact placement (:func:`tune_pd`,
    :func:`tune_pid`) can leave another pole unstable; this minimises the distance of the
    dominant (rightmost) pole to ``target`` subject to every pole having a real part below
    ``-min_decay`` (rad/s).  ``kind`` is ``'pd'`` or ``'pid'``.
    """
    from scipy.optimize import minimize
    s = complex(target)
    charf = pd_characteristic if kind == 'pd' else pid_characteristic
    start = tune_pd(a, omega0, s) if kind == 'pd' else tune_pid(a, omega0, s)

    def cost(k: np.ndarray) -> float:
        roots = np.roots(np.trim_zeros(charf(*k, a, omega0), 'f'))
        worst = float(np.max(roots.real))
        dom = roots[np.argmax(roots.real + 1e-9 * np.abs(roots.imag))]
        dist = abs(complex(dom.real, abs(dom.imag)) - complex(s.real, abs(s.imag)))
        pen = max(0.0, worst + min_decay)
        return dist + 1e3 * pen

    best = None
    for k0 in (np.array(start), np.array(start) * 0.5, np.ones(len(start)) * 0.1,
               -np.ones(len(start)) * 0.5):
        res = minimize(cost, k0, method='Nelder-Mead',
                       options={'xatol': 1e-8, 'fatol': 1e-10, 'maxiter': 4000})
        if best is None or res.fun < best.fun:
            best = res
    return tuple(float(v) for v in best.x)


def is_stable(poly: np.ndarray) -> bool:
    """All roots in the open left half-plane."""
    return bool(np.all(np.roots(np.trim_zeros(poly, 'f')).real < 0))


def max_real(poly: np.ndarray) -> float:
    """Largest real part of the roots (rad/s)."""
    return float(np.max(np.roots(np.trim_zeros(poly, 'f')).real))


__all__ = ['PidConfig', 'PidController', 'is_stable', 'max_real', 'pd_characteristic',
           'pid_characteristic', 'printed_characteristic', 'tune_closest', 'tune_pd',
           'tune_pid']
