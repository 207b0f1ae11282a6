"""The identification experiment: smooth moves between random levels, rests between.

Its feasibility on the arm: the predicted peaks of command and deflection.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import functools
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.platforms import Platform
from flexarm_core.validate import as_float, check_keys, non_negative, positive

Array = NDArray[np.float64]


# C4 smoothstep: sigma(0) = 0, sigma(1) = 1, derivatives 1..4 zero at both ends
_SMOOTH = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
_SMOOTH_D = [_SMOOTH.deriv(k) for k in range(5)]


@dataclass(frozen=True)
class IdentificationReference:
    """Smooth motor moves between pseudo-random levels, each followed by a rest.

    Level ``i`` is ``start + amplitude * u_i`` with ``u_i`` drawn uniformly in [-1, 1]
    (``numpy.random.default_rng(seed)``), at least ``amplitude / 2`` from the previous level,
    and the last move returns to ``start``.  Move ``i`` lasts ``move_times[i % len]`` s and
    follows the C4 smoothstep ``126 u^5 - 420 u^6 + 540 u^7 - 315 u^8 + 70 u^9`` (position to
    snap continuous, zero at both ends); then the reference rests ``rest`` s.

    Attributes
    ----------
    amplitude : float
        Largest excursion from ``start`` (rad).
    moves : int
        Number of moves (>= 2).
    move_times : tuple of float
        Durations of the moves, cycled (s).
    rest : float
        Rest after every move (s).
    start, t0 : float
        Starting position (rad) and time of the first move (s).
    seed : int
        Seed of the levels.
    """

    amplitude: float
    moves: int = 12
    move_times: tuple[float, ...] = (0.15, 0.3, 0.6)
    rest: float = 1.5
    start: float = 0.0
    t0: float = 0.5
    seed: int = 0
    levels: tuple[float, ...] = field(init=False, repr=False)
    starts: tuple[float, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        positive(self.amplitude, 'reference.amplitude')
        if not isinstance(self.moves, int) or isinstance(self.moves, bool) or self.moves < 2:
            raise ConfigError(f'must be an integer >= 2, got {self.moves!r}',
                              key='reference.moves')
        if not self.move_times:
            raise ConfigError('must list at least one duration (s)', key='reference.move_times')
        for i, tau in enumerate(self.move_times):
            positive(tau, f'reference.move_times[{i}]')
        non_negative(self.rest, 'reference.rest')
        as_float(self.start, 'reference.start')
        non_negative(self.t0, 'reference.t0')
        rng = np.random.default_rng(self.seed)
        levels = [0.0]
        for _ in range(self.moves - 1):
            while True:
                u = float(rng.uniform(-1.0, 1.0))
                if abs(u - levels[-1]) >= 0.5:
                    break
            levels.append(u)
        levels.append(0.0)
        object.__setattr__(self, 'levels',
                           tuple(self.start + self.amplitude * u for u in levels))
        starts, t = [], float(self.t0)
        for i in range(self.moves):
            starts.append(t)
            t += self.move_times[i % len(self.move_times)] + self.rest
        object.__setattr__(self, 'starts', tuple(starts))

    @property
    def target(self) -> float:
        """Final position (rad): the start."""
        return float(self.start)

    def _tau(self, i: int) -> float:
        return float(self.move_times[i % len(self.move_times)])

    @property
    def end_time(self) -> float:
        """End of the last move (s); a rest follows."""
        return self.starts[-1] + self._tau(self.moves - 1)

    @property
    def duration(self) -> float:
        """End of the last rest (s); the experiment lasts ``duration - t0``."""
        return self.end_time + self.rest

    @property
    def breakpoints(self) -> list[float]:
        """Start and end of every move (s)."""
        return [x for i, s in enumerate(self.starts) for x in (s, s + self._tau(i))]

    def derivatives(self, t: ArrayLike) -> Array:
        """Position..snap at ``t``, shape ``t.shape + (5,)`` (rad, rad/s, ...)."""
        tt = np.asarray(t, dtype=float)
        out = np.zeros(tt.shape + (5,))
        out[..., 0] = self.levels[0]
        for i, s in enumerate(self.starts):
            tau = self._tau(i)
            lo, hi = self.levels[i], self.levels[i + 1]
            after = tt >= s + tau
            out[..., 0] = np.where(after, hi, out[..., 0])
            inside = (tt >= s) & ~after
            if np.any(inside):
                u = np.clip((tt - s) / tau, 0.0, 1.0)
                for k in range(5):
                    val = (hi - lo) * _SMOOTH_D[k](u) / tau ** k + (lo if k == 0 else 0.0)
                    out[..., k] = np.where(inside, val, out[..., k])
        return out


MARGIN_VOLTAGE = 0.8
"""The experiment may plan at most this fraction of the command range (the motor loop's
feedback needs the rest)."""
MARGIN_DEFLECTION = 0.5
"""... and at most this fraction of the platform's deflection limit."""
STIFFNESS_ERROR = 0.2
"""The experiment is planned for a stiffness anywhere within this fraction of the base
platform's (the arm is not identified yet): its peaks are the worst over the band."""
BAND_POINTS = 161
"""Stiffnesses the band is sampled at.  The ringing of the undamped moves adds with a phase
that moves by ``w0 t STIFFNESS_ERROR / (BAND_POINTS - 1)`` between neighbours (w0 goes as the
square root of the stiffness): 0.2-0.7 rad over the shipped experiments' 22-33 s.  Against
1601 points on the four platforms' experiments of docs/identification.md, the sampled worst
deflection is within 0.14 % and the voltage within 0.002 %."""


def predicted_peaks(ref: IdentificationReference, platform: Platform, payload: float,
                    dt: float = 1e-3, model: str = 'single_mass',
                    stiffness_error: float = STIFFNESS_ERROR) -> dict[str, float]:
    """Peak deflection (rad) and voltage (V) the experiment asks of the arm.

    The motor is assumed to follow the reference exactly; the undamped beam (no damping: the
    ringing of every move is kept, the worst case) then deflects by

        delta'' + (alpha delta + beta delta^3) / cos^2(gamma delta) = theta_r''

    the tip equation (2.67) with delta = theta_m - theta_t: the single-mass beam (2.41),
    alpha = w0^2, beta = gamma = 0 (solved exactly with the acceleration held over steps of
    ``dt``), or with ``model='nonlinear'`` the platform's large-deflection law (Table 2.6,
    scaled to ``payload``; classical RK4 at ``dt``).  The stiffness (alpha, beta) is taken
    at :data:`BAND_POINTS` factors over ``1 -+ stiffness_error`` and the peaks are the worst
    over the band; the motor equation (2.1) needs ``V = (J theta_r'' + nu theta_r' +
    G_coup) / (Km nr)`` with G_coup = m l^2 (alpha delta + ...).

    Returns
    -------
    dict
        ``deflection`` (rad) and ``voltage`` (V), the worst over the band;
        ``deflection_nominal`` at the platform's stiffness; ``stiffness_factor`` where the
        deflection is worst; ``duration`` (s).
    """
    if model not in ('single_mass', 'nonlinear'):
        raise ConfigError(f"must be 'single_mass' or 'nonlinear', got {model!r}",
                          key='model.type')
    if not 0.0 <= stiffness_error < 1.0:
        raise ConfigError(f'must be in [0, 1), got {stiffness_error!r}', key='stiffness_error')
    act = platform.actuator
    ml2 = payload * platform.link.length ** 2
    factors = np.unique(np.concatenate([
        np.linspace(1.0 - stiffness_error, 1.0 + stiffness_error, BAND_POINTS), [1.0]]))
    if model == 'nonlinear':
        from flexarm_core.models.nonlinear import nonlinear_model
        nl = nonlinear_model(platform, payload)
        alpha, beta, gamma = nl.alpha * factors, nl.beta * factors, nl.gamma
    else:
        alpha, beta, gamma = platform.omega0(payload) ** 2 * factors, 0.0 * factors, 0.0
    t = np.arange(ref.t0, ref.duration + dt, dt)      # at rest before the first move
    d = ref.derivatives(t)
    acc = d[:, 2]
    n, b = len(t), len(factors)
    delta = np.empty((n, b))
    if model == 'single_mass':
        # exact discretisation of the oscillators driven by a piecewise-constant acceleration
        w0 = np.sqrt(alpha)
        cw, sw = np.cos(w0 * dt), np.sin(w0 * dt)
        x, v = np.zeros(b), np.zeros(b)
        g0, g1 = (1.0 - cw) / w0 ** 2, sw / w0
        for k in range(n):
            delta[k] = x
            x, v = cw * x + sw / w0 * v + g0 * acc[k], -w0 * sw * x + cw * v + g1 * acc[k]
    else:
        mid = ref.derivatives(t + dt / 2)[:, 2]
        acc_next = np.append(acc[1:], ref.derivatives(t[-1:] + dt)[:, 2])

        def f(x: Array, a: float) -> Array:
            return a - (alpha * x + beta * x ** 3) / np.cos(gamma * x) ** 2
        x, v = np.zeros(b), np.zeros(b)
        for k in range(n):
            delta[k] = x
            k1x, k1v = v, f(x, acc[k])
            k2x, k2v = v + dt / 2 * k1v, f(x + dt / 2 * k1x, mid[k])
            k3x, k3v = v + dt / 2 * k2v, f(x + dt / 2 * k2x, mid[k])
            k4x, k4v = v + dt * k3v, f(x + dt * k3x, acc_next[k])
            x = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    torque = ml2 * (alpha * delta + beta * delta ** 3) / np.cos(gamma * delta) ** 2
    volts = (act.j_link * acc[:, None] + act.nu_link * d[:, 1, None] + torque) \
        / act.torque_gain
    peak = np.max(np.abs(delta), axis=0)
    worst = int(np.argmax(peak))
    return {'deflection': float(peak[worst]), 'voltage': float(np.max(np.abs(volts))),
            'deflection_nominal': float(peak[int(np.argmin(np.abs(factors - 1.0)))]),
            'stiffness_factor': float(factors[worst]),
            'duration': float(ref.duration - ref.t0)}


def check_feasible(ref: IdentificationReference, platform: Platform, payload: float,
                   model: str = 'single_mass') -> None:
    """Refuse an experiment beyond the platform's limits, naming the bound.

    The peaks of :func:`predicted_peaks` (``model``: the scenario's beam, single-mass or
    nonlinear), the worst over a stiffness within :data:`STIFFNESS_ERROR` of the platform's.

    Raises
    ------
    InfeasibleError
        ``identification voltage`` when the planned command exceeds
        :data:`MARGIN_VOLTAGE` v_max, ``identification deflection`` when the beam would
        deflect more than :data:`MARGIN_DEFLECTION` of ``limits.deflection``.
    """
    peaks = predicted_peaks(ref, platform, payload, model=model)
    band = (f'(the worst over a stiffness of {1 - STIFFNESS_ERROR:g}-{1 + STIFFNESS_ERROR:g} x '
            f"the platform's, at {peaks['stiffness_factor']:.3g} x)")
    v_lim = MARGIN_VOLTAGE * platform.actuator.v_max
    if peaks['voltage'] > v_lim:
        raise InfeasibleError(
            'identification voltage', f"the moves need {peaks['voltage']:.3g} V > "
            f'{MARGIN_VOLTAGE:g} v_max = {v_lim:.3g} V {band}: lower reference.amplitude or '
            'lengthen reference.move_times')
    d_lim = MARGIN_DEFLECTION * platform.limits.deflection
    if peaks['deflection'] > d_lim:
        raise InfeasibleError(
            'identification deflection', f"the beam would deflect {peaks['deflection']:.3g} rad"
            f' {band} > {MARGIN_DEFLECTION:g} limits.deflection = {d_lim:.3g} rad: lower '
            'reference.amplitude')


REFERENCE_KEYS = {'type', 'amplitude', 'moves', 'move_times', 'rest', 'start', 't0', 'seed'}


def identification_reference(cfg: dict[str, Any], scenario: Any, source: str | None
                             ) -> IdentificationReference:
    """Build ``reference: {type: identification, ...}`` and check it against the platform."""
    check_keys(cfg, REFERENCE_KEYS, {'amplitude'}, 'reference', source)
    times = cfg.get('move_times', (0.15, 0.3, 0.6))
    if not isinstance(times, (list, tuple)):
        times = [times]
    seed = cfg.get('seed', 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f'must be a non-negative integer, got {seed!r}', source,
                          'reference.seed')
    try:
        ref = IdentificationReference(
            amplitude=cfg['amplitude'], moves=cfg.get('moves', 12),
            move_times=tuple(as_float(x, f'reference.move_times[{i}]')
                             for i, x in enumerate(times)),
            rest=cfg.get('rest', 1.5), start=cfg.get('start', 0.0), t0=cfg.get('t0', 0.5),
            seed=seed)
    except ConfigError as exc:
        raise ConfigError(str(exc), source) from None
    kind = scenario.model_spec.get('type', 'single_mass')
    _check_feasible_once(dataclasses.replace(ref, start=0.0, t0=0.0), scenario.platform,
                         float(scenario.payload),
                         'nonlinear' if kind in ('nonlinear', 'nonlinear_chain')
                         else 'single_mass')
    return ref


@functools.lru_cache(maxsize=32)
def _check_feasible_once(ref: IdentificationReference, platform: Platform, payload: float,
                         model: str) -> None:
    """:func:`check_feasible` of an experiment moved to start 0 at t = 0, once a process.

    The peaks depend on the moves, not on where or when they start (the beam sees the motor's
    acceleration; the voltage its velocity, acceleration and the deflection): a shifted
    experiment's peaks equal these to 1e-10.  Its check takes 0.4 s (the stiffness band), and
    the trajectory server's ``~/identify`` and a controller's parameter change build the
    experiment again in their loops' thread: with the scenario's check done at load, neither
    stalls its loop.  A refusal is not kept (it raises again).
    """
    check_feasible(ref, platform, payload, model)
