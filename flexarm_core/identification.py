"""Identification of a user's arm from a recorded experiment (issue 16).

The experiment (:class:`IdentificationReference`, ``reference: {type: identification}``) is
a sequence of short, smooth motor moves between pseudo-random levels, each followed by a
rest: the moves excite the actuator over a wide band (a move of duration tau has its energy
up to about 1/tau Hz), and in every rest the beam rings freely on the held hub.

The fit (:func:`identify`) uses the single-mass model the chapter 5 design rests on,
(2.35)-(2.42) and (2.1)-(2.7) on the link side, in two linear least-squares regressions:

* **link** -- (2.63) with ``delta = theta_m - theta_t = G_coup / c``: the gauge voltage
  ``v_g = k_g delta + o`` obeys

      v_g'' = k_g theta_m'' + k_g xi_a theta_m' - xi v_g' - w0^2 (v_g - o)

  (``xi_a`` = xi for absolute damping, 0 for relative), so the regression of v_g'' on
  ``[theta_m'', theta_m', v_g', v_g, 1]`` gives w0^2 (2.41), the damping xi (damping ratio
  ``zeta = xi / (2 w0)``), the gauge's volts per radian of deflection ``k_g`` and its
  offset, with no calibration of the gauge: the deflection is measured in radians as
  ``delta = (v_g - o) / k_g``.  The noisiest signal (the gauge's second derivative) is the
  regression's output, so its noise does not bias the estimates.
* **motor** -- the motor equation on the link side, ``J theta_m'' + nu theta_m' +
  tau_c sgn(theta_m') = Km nr V - c delta`` (2.1)-(2.4), on the samples where the motor moves
  (|theta_m'| above 5 % of its peak: Coulomb friction is defined by the sign of a velocity).

The two equations hold up to one common scale (multiply J, nu, tau_c, Km nr and c by the
same number): one absolute value has to be given, the *anchor*: the motor's torque constant
km (from its datasheet, the default: ``km`` of the base platform), or the payload mass
(weighed: ``payload``), which with w0 and the link length gives c = w0^2 m l^2 (2.41).  The
other follows: m = c / (w0^2 l^2), or Km.  The gauge's volts per N m is k_g / c.

All signals of a regression pass through the same zero-phase Butterworth low-pass
(``scipy.signal.butter`` + ``sosfiltfilt``) before the derivatives are taken (central
differences): a linear filter applied to every term keeps a linear equation true, so the
filter removes noise without biasing the fit.  The derivatives are five-point central
differences (relative error (w dt)^4 / 30), and the command is the zero-order hold's
staircase as seen at the sample times (:func:`zoh_at_samples`): both keep the discrete
record consistent with the continuous equations to 1e-5 at 10 Hz and 500 Hz sampling.

Uncertainty: the regression residuals are coloured by the filter, so the standard errors
are Newey-West heteroscedasticity and autocorrelation consistent (HAC) ones (W. K. Newey and
K. D. West, "A simple, positive semi-definite, heteroskedasticity and autocorrelation
consistent covariance matrix", Econometrica 55(3), 703-708, 1987), Bartlett weights, lag
window of 3 / (fc dt) samples; derived values carry them by first-order propagation.
They see what the residual shows, not the method's own error (filters, derivatives, encoder
quantisation correlated with the motion, the delay search), which :func:`method_error`
measures by replaying the experiment on the identified arm (a GUM type-B term); each
reported standard error is ``hypot(std_a, std_b)`` of the two.
Where a value's standard error exceeds 10 % of it (or Coulomb friction is within two
standard errors of zero) a warning says the excitation did not make it identifiable.

Model fit: a cubic stiffness term added to the link regression tests the beam's linearity
(:func:`linearity_check`), and the gauge spectrum's resonances (:func:`resonances`) show a
mode the single-mass model leaves out; either gives a warning naming what it found.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import functools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.platforms import Platform
from flexarm_core.validate import (as_float, check_keys, non_negative, non_negative_int,
                                   positive)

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


# --- the fit ------------------------------------------------------------------------------

@dataclass(frozen=True)
class ExperimentData:
    """One recorded experiment, sampled every ``dt``.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s), uniform.
    theta_m : ndarray, shape (N,)
        Encoder angle, link side (rad).
    gauge : ndarray, shape (N,)
        Strain-gauge amplifier output (V), raw (not tared).
    command : ndarray, shape (N,)
        Motor command applied from sample k to sample k + 1 (V).
    """

    t: Array
    theta_m: Array
    gauge: Array
    command: Array

    def __post_init__(self) -> None:
        n = None
        for key in ('t', 'theta_m', 'gauge', 'command'):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.ndim != 1:
                raise ConfigError(f'must be one-dimensional, got shape {v.shape}', key=key)
            if not np.all(np.isfinite(v)):
                raise ConfigError(f'{int(np.sum(~np.isfinite(v)))} non-finite samples',
                                  key=key)
            n = len(v) if n is None else n
            if len(v) != n:
                raise ConfigError(f'has {len(v)} samples, t has {n}', key=key)
            object.__setattr__(self, key, v)
        if n is None or n < 200:
            raise ConfigError(f'need at least 200 samples, got {n}', key='t')
        steps = np.diff(self.t)
        dt = float(np.median(steps))
        if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
            raise ConfigError(f'samples must be uniform in time: steps from {steps.min():.6g} '
                              f'to {steps.max():.6g} s', key='t')

    @property
    def dt(self) -> float:
        """Sample time (s)."""
        return float(np.median(np.diff(self.t)))


@dataclass(frozen=True)
class Estimate:
    """A value with its standard error; ``given`` when it was an input, not a fit.

    ``std`` is the standard uncertainty to use: with the method's error measured
    (:func:`method_error`) it is ``hypot(std_a, std_b)``, the regression's HAC standard error
    (type A) and the replays' type-B term; without, the HAC one (``std_a``, ``std_b`` None).
    """

    value: float
    std: float
    given: bool = False
    std_a: float | None = None
    std_b: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """``{value, std}`` (``std_a``, ``std_b`` when measured; ``given: true`` for an anchor)."""
        out: dict[str, Any] = {'value': self.value, 'std': self.std}
        if self.std_b is not None:
            out['std_a'] = self.std_a
            out['std_b'] = self.std_b
        if self.given:
            out['given'] = True
        return out


@dataclass
class IdentificationResult:
    """What :func:`identify` found.

    Attributes
    ----------
    values : dict of str to Estimate
        ``natural_frequency`` (rad/s), ``damping_ratio``, ``damping`` (xi, 1/s),
        ``stiffness`` (c, N m/rad), ``payload`` (kg; the tip mass, see ``beam``),
        ``effective_payload`` (kg, the single-mass (2.41) one), ``jm`` (kg m^2) and ``nu`` (N m s),
        ``coulomb`` (N m) on the motor side, ``km`` (N m/V), ``gauge_gain`` (V per N m),
        ``gauge_per_rad`` (k_g, V/rad), ``gauge_offset`` (V).
    fit : dict
        Per regression: ``fit_percent`` 100 (1 - |y - y_hat| / |y - mean y|), ``samples``,
        ``cutoff`` (Hz).
    warnings : list of str
        Values the excitation did not make identifiable, and other doubts.
    anchor : str
        ``km`` or ``payload``.
    notes : list of str
        How a value was read (the payload's beam correction).
    beam : str
        The beam assumption (:data:`BEAMS`).
    method_error : dict or None
        What :func:`method_error` measured: ``replays`` identified, ``seed``,
        ``gauge_noise_std`` (V, the white noise the replays add) and ``mean_error`` per value
        (the replays' mean minus the identified value).  None when not measured.
    """

    values: dict[str, Estimate]
    fit: dict[str, dict[str, float]]
    warnings: list[str]
    anchor: str
    base: Platform
    notes: list[str] = field(default_factory=list)
    beam: str = 'distributed'
    method_error: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        out: dict[str, Any] = {k: v.as_dict() for k, v in self.values.items()}
        fit = {name: {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                      for k, v in d.items()} for name, d in self.fit.items()}
        out.update({'fit': fit, 'warnings': list(self.warnings), 'anchor': self.anchor,
                    'base_platform': self.base.name, 'beam': self.beam,
                    'notes': list(self.notes), 'method_error': self.method_error})
        return out


def _lowpass(x: Array, fc: float, dt: float) -> Array:
    from scipy.signal import butter, sosfiltfilt
    sos = butter(4, fc, fs=1.0 / dt, output='sos')
    return sosfiltfilt(sos, x)


_D5 = np.array([-1.0, 8.0, 0.0, -8.0, 1.0]) / 12.0
"""Five-point central difference, relative error (w dt)^4 / 30 at w."""
_ZOH = np.array([-1.0, 25.0, 25.0, -1.0]) / 48.0
"""Weights of V[k-2], V[k-1], V[k], V[k+1]: the zero-order-hold command seen at t_k, i.e. a
half-sample delay with the hold's amplitude sinc(w dt / 2), to (w dt)^4."""


def _d(x: Array, dt: float) -> Array:
    out = np.gradient(x, dt)
    out[2:-2] = np.convolve(x, _D5, mode='valid') / dt
    return out


def zoh_at_samples(command: Array) -> Array:
    """The held command V(t) of a zero-order hold, as seen at the sample times t_k.

    ``command[k]`` acts from t_k to t_(k+1); a continuous equation evaluated at t_k sees the
    hold's staircase, whose spectrum is the sequence's times ``sinc(w dt/2) e^(-i w dt/2)``.
    The four-tap filter :data:`_ZOH` has that response to fourth order in w dt (the plain
    mean of V[k-1] and V[k] has cos(w dt/2) instead, 0.13 % low at 10 Hz and 500 Hz).
    """
    v = np.asarray(command, dtype=float)
    padded = np.concatenate([[v[0], v[0]], v, [v[-1]]])
    return np.convolve(padded, _ZOH[::-1], mode='valid')


def hac_regression(x: Array, y: Array, lags: int) -> tuple[Array, Array, float]:
    """Least squares ``y ~ x`` with Newey-West (1987) HAC covariance.

    Parameters
    ----------
    x : ndarray, shape (N, p)
        Regressors.
    y : ndarray, shape (N,)
        Output.
    lags : int
        Bartlett window length L (samples).

    Returns
    -------
    beta : ndarray, shape (p,)
    cov : ndarray, shape (p, p)
        (X'X)^-1 S (X'X)^-1 with S = G_0 + sum_l (1 - l/(L+1)) (G_l + G_l'),
        G_l = sum_t u_t u_(t-l)', u_t = x_t e_t.
    fit_percent : float
        100 (1 - |e| / |y - mean y|).
    """
    scale = np.sqrt(np.mean(x * x, axis=0))
    scale[scale == 0] = 1.0
    xs = x / scale
    beta_s, *_ = np.linalg.lstsq(xs, y, rcond=None)
    e = y - xs @ beta_s
    u = xs * e[:, None]
    s = u.T @ u
    for lag in range(1, max(0, lags) + 1):
        g = u[lag:].T @ u[:-lag]
        s += (1.0 - lag / (lags + 1.0)) * (g + g.T)
    xtx_inv = np.linalg.pinv(xs.T @ xs)
    cov_s = xtx_inv @ s @ xtx_inv
    beta = beta_s / scale
    cov = cov_s / np.outer(scale, scale)
    den = float(np.linalg.norm(y - np.mean(y)))
    fit = 100.0 * (1.0 - float(np.linalg.norm(e)) / den) if den > 0 else float('nan')
    return beta, cov, fit


def linearity_check(x: Array, y: Array, lags: int, i_w2: int, deflection: Array,
                    quadrature: Array) -> dict[str, float]:
    """Does the record's beam obey the linear (2.63)?  Two views of the same link regression.

    * The decision: the regression with a cubic stiffness term ``delta^3`` added (the first
      term a hardening or softening beam adds: (2.67)'s ``(alpha d + beta d^3) /
      cos^2(gamma d)`` expands to ``alpha d + (beta + alpha gamma^2) d^3 + ...``); on a
      linear beam its coefficient is 0 to within its (HAC) standard error, ``cubic_t`` is
      the ratio.
    * The size, for the message: w0 fitted apart on the samples whose deflection amplitude
      is under and over the median (the amplitude of a free oscillation at every phase:
      ``hypot(delta, delta' / w0)``).  A hardening beam rings faster at large amplitude
      (harmonic balance: w^2 = w0^2 + 3/4 b A^2 for ``delta'' + w0^2 delta + b delta^3 = 0``).
      The rows of the other half are zeroed, not dropped, so the HAC lags stay lags in time.

    Parameters
    ----------
    x : ndarray, shape (N, p)
        The link regression's regressors; column ``i_w2`` carries -w0^2.
    y : ndarray, shape (N,)
        Its output.
    lags : int
        HAC window (samples).
    deflection, quadrature : ndarray, shape (N,)
        delta (rad) and delta' / w0 (rad), as the gauge measures them.

    Returns
    -------
    dict
        ``cubic_t``; ``split`` (rad: the median amplitude), ``low``/``high`` (w0 under and
        over it, rad/s) and their standard errors ``low_std``/``high_std``.
    """
    scale = float(np.max(np.abs(deflection))) or 1.0
    b, c, _ = hac_regression(np.column_stack([x, (deflection / scale) ** 3]), y, lags)
    out: dict[str, float] = {'cubic_t': float(b[-1] / math.sqrt(c[-1, -1])) if c[-1, -1] > 0
                             else 0.0}
    amplitude = np.hypot(deflection, quadrature)
    med = float(np.median(amplitude))
    out['split'] = med
    for name, rows in (('low', amplitude <= med), ('high', amplitude > med)):
        bh, ch, _ = hac_regression(np.where(rows[:, None], x, 0.0), np.where(rows, y, 0.0),
                                   lags)
        w2 = -float(bh[i_w2])
        w = math.sqrt(w2) if w2 > 0 else float('nan')
        out[name] = w
        out[f'{name}_std'] = float(math.sqrt(ch[i_w2, i_w2])) / (2.0 * w) if w2 > 0 else math.inf
    return out


def resonances(f: Array, pxx: Array) -> list[dict[str, float]]:
    """The gauge spectrum's resonances, each with its share of the gauge's power.

    A resonance is a peak standing :data:`RESONANCE_PROMINENCE` times over the spectrum's
    median above 0.2 Hz and holding at least :data:`RESONANCE_POWER` of the gauge's power
    (not a side lobe of another).

    Parameters
    ----------
    f, pxx : ndarray, shape (F,)
        Welch frequencies (Hz) and power spectral density of the tared gauge signal.

    Returns
    -------
    list of dict
        ``frequency`` (Hz) and ``power`` (the fraction of the gauge's variance within the
        peak's width at half prominence), strongest first.
    """
    from scipy.signal import find_peaks
    band = f > 0.2
    if not np.any(band) or not np.sum(pxx) > 0:
        return []
    floor = float(np.median(pxx[band]))
    idx, props = find_peaks(pxx, prominence=RESONANCE_PROMINENCE * floor, width=0,
                            rel_height=0.5)
    total = float(np.sum(pxx))
    out = []
    for i, lo, hi in zip(idx, props['left_ips'], props['right_ips']):
        part = float(np.sum(pxx[int(math.floor(lo)):int(math.ceil(hi)) + 1])) / total
        if f[i] > 0.2 and part >= RESONANCE_POWER:
            out.append({'frequency': float(f[i]), 'power': part})
    return sorted(out, key=lambda r: -r['power'])


def _noise_gain(fc: float, dt: float, order: int) -> float:
    """Variance gain sum(h^2) of low-pass then ``order`` derivatives, for white noise."""
    n = int(round(40.0 / (fc * dt))) | 1
    imp = np.zeros(2 * n + 1)
    imp[n] = 1.0
    h = _lowpass(imp, fc, dt)
    for _ in range(order):
        h = _d(h, dt)
    return float(np.sum(h[5:-5] ** 2))


MOTOR_CUTOFFS = (20.0, 14.0, 10.0, 7.0, 5.0, 3.5, 2.5)
"""Candidate low-pass frequencies (Hz) of the motor regression, highest first."""
EIV_BOUND = 1e-3
"""Largest ratio of the encoder's quantisation noise to the acceleration column's variance:
the errors-in-variables bias of J (an attenuation by that ratio) stays below 0.1 %."""


def motor_cutoff_for(theta_m: Array, dt: float, resolution: float) -> tuple[float, float]:
    """The highest of :data:`MOTOR_CUTOFFS` (below 0.4 Nyquist) meeting :data:`EIV_BOUND`.

    The encoder's quantisation error, uniform over one count (variance res^2 / 12, white),
    reaches the acceleration column through the low-pass and two differentiators, whose
    variance gain sum(h^2) is computed from their impulse response; the signal's variance is
    that of the filtered acceleration itself.  Returns (cutoff, noise ratio).
    """
    best = (MOTOR_CUTOFFS[-1], float('inf'))
    for fc in MOTOR_CUTOFFS:
        if fc >= 0.2 / dt:
            continue
        acc = _d(_d(_lowpass(theta_m, fc, dt), dt), dt)
        sig = float(np.var(acc))
        ratio = resolution ** 2 / 12.0 * _noise_gain(fc, dt, 2) / sig if sig > 0 else 0.0
        if ratio <= EIV_BOUND:
            return fc, ratio
        best = (fc, ratio)
    return best


MIN_INDEPENDENT = 50
"""Fewest independent samples (samples x 2 cutoff x dt, the low-pass's bandwidth) for a
regression's values to be trusted: ten per coefficient."""
FIT_WARN = 80.0
"""A regression explaining less than this percentage of its output flags its values."""
NONLINEAR_T = 4.0
"""|cubic stiffness coefficient| / its standard error above which the beam is reported not
linear (:func:`linearity_check`): 4 standard errors, the band the tests judge values by
(on the shipped platforms' linear beams the ratio stayed within 2.1 over twelve records)."""
SECOND_MODE_POWER = 0.10
"""A resonance above the link fit's low-pass holding this fraction of the gauge's power is
reported as a mode the single-mass model leaves out."""
RESONANCE_PROMINENCE = 100.0
"""A gauge-spectrum peak standing this many times over the spectrum's median is a
resonance (:func:`resonances`)."""
RESONANCE_POWER = 1e-3
"""A resonance holds at least this fraction of the gauge's power (smaller peaks are the side
lobes of another or noise)."""
REL_STD_WARN = 0.10
"""A value whose standard error exceeds this fraction of it is reported as not identified."""
MAX_DELAY_S = 0.5
"""s: the longest command delay identification looks for (the plant's and bridge's default
watchdog: a command older than that never drives the arm)."""
COULOMB_SIGMAS = 3.0
"""Coulomb friction goes into a platform file only above this many standard errors (a
frictionless arm gets 0 there but for 0.27 % of records; at 2 it was about 5 %)."""


SATURATION_WARN = 0.01
"""A command at the amplifier's limit in more than this fraction of the samples gets a
warning naming the motor values (the experiment as planned stays under 0.8 v_max)."""
REPLAYS = 8
"""Replays of the experiment :func:`identify` simulates to measure the method's own error."""
MAX_REPLAYS = 64
"""At most this many (each costs one identification, about 0.25 s for the carbon record)."""


BEAMS = ('distributed', 'massless')
"""What the beam's mass does in :func:`identify`: a real beam's (``distributed``: the base's
link mass, density x area x length, enters through the clamped beam's first mode) or none
(``massless``: the single-mass model (2.41) itself, e.g. a simulated single-mass plant)."""


def clamped_frequency(stiffness: float, beam_mass: float, length: float,
                      tip_mass: float) -> float:
    """First natural frequency (rad/s) of a beam clamped at the hub with a tip mass.

    The distributed Euler-Bernoulli beam of :mod:`flexarm_core.models.distributed` with an
    infinite hub inertia: E Iz = c l / 3 (2.38), linear density m_b / l.  With the motor
    held by its loop the gauge rings at this frequency; for a massless beam it is the
    single-mass sqrt(c / (m l^2)) (2.41), and the effective single-mass payload of a beam
    of mass m_b is c / (omega^2 l^2): m plus about 0.24 m_b.
    """
    from flexarm_core.models.distributed import mode_frequencies
    if beam_mass <= 0.0:
        return math.sqrt(stiffness / (tip_mass * length ** 2))
    return float(mode_frequencies(stiffness * length / 3.0, beam_mass / length, length,
                                  math.inf, tip_mass, 0.0, 1)[1][0])


def tip_mass_for(stiffness: float, beam_mass: float, length: float, omega: float) -> float:
    """The tip mass (kg) whose clamped beam (:func:`clamped_frequency`) rings at ``omega``.

    Raises
    ------
    InfeasibleError
        When no positive tip mass does (the beam alone rings slower than ``omega``).
    """
    from scipy.optimize import brentq
    m_eff = stiffness / (omega ** 2 * length ** 2)
    if beam_mass <= 0.0:
        return m_eff

    def gap(m: float) -> float:
        return clamped_frequency(stiffness, beam_mass, length, m) - omega
    lo = 1e-6 * max(m_eff, beam_mass)
    if gap(lo) <= 0.0:
        raise InfeasibleError('identification payload',
                              f'the beam alone ({beam_mass * 1e3:.3g} g) rings below the '
                              f'identified {omega:.4g} rad/s: no tip mass fits')
    return float(brentq(gap, lo, m_eff, xtol=1e-12, rtol=1e-12))


def identify(data: ExperimentData, base: Platform, payload: float | None = None,
             damping_mode: str = 'absolute', cutoff: float | None = None,
             motor_cutoff: float | None = None, max_delay: int = 0,
             beam: str = 'distributed', replays: int = REPLAYS,
             seed: int = 0) -> IdentificationResult:
    """Identify the single-mass arm of ``data`` (see the module docstring for the method).

    Parameters
    ----------
    data : ExperimentData
        The recorded experiment.
    base : Platform
        Gives what is not identified: gear ratio nr, link length l, and the anchor km
        unless ``payload`` is given.
    payload : float, optional
        Weighed payload (kg): the anchor instead of km, which is then identified.
    damping_mode : str
        ``absolute`` or ``relative`` damping in (2.63) (the regression's theta_m' column).
    cutoff : float, optional
        Low-pass of the link regression (Hz); default 3 times the gauge's spectral peak,
        at least 2 Hz (the strongest resonance below 0.8 of the Nyquist frequency over 3
        when a higher mode's peak is above it).
    motor_cutoff : float, optional
        Low-pass of the motor regression (Hz); default from :func:`motor_cutoff_for` with
        the base's encoder resolution.
    max_delay : int
        Largest command delay (samples) to look for: a rig driven in realtime applies a
        command some samples after the one it was computed for; the delay that explains the
        motor equation best (highest fit) is used and reported (``fit.motor.delay``).  At
        most :data:`MAX_DELAY_S` in samples; when the best is the limit and the fit still
        improves one sample further, ``fit.motor.delay_beyond_limit`` is set and a warning
        says so.
    beam : str
        One of :data:`BEAMS`.  ``distributed`` (a real arm): the regressions give the
        single-mass effective payload c / (omega^2 l^2) (``effective_payload``), and
        ``payload`` is the tip mass whose clamped distributed beam of the base's mass rings
        at the identified frequency (:func:`tip_mass_for`; about 0.24 m_b less); with a
        weighed ``payload`` the stiffness is the one that rings at that frequency with it.
        ``massless``: the payload is the effective one (2.41).  ``notes`` says which.
    replays : int
        Simulated replays of the experiment on the identified arm that measure the method's
        own error (:func:`method_error`): each value's ``std`` is then
        ``hypot(std_a, std_b)``, its HAC standard error and that type-B term.  0: the HAC
        standard error alone (``std_a``, ``std_b`` None), as for an arm with no physical
        replay (a non-positive jm, stiffness or payload; a warning says so).  At most
        :data:`MAX_REPLAYS`.
    seed : int
        Seed (>= 0) of the replays' noise and encoder phases.

    Returns
    -------
    IdentificationResult
    """
    replays = non_negative_int(replays, 'replays')
    if replays > MAX_REPLAYS:
        raise ConfigError(f'must be at most {MAX_REPLAYS}, got {replays}', key='replays')
    seed = non_negative_int(seed, 'seed')
    result = _fit(data, base, payload, damping_mode, cutoff, motor_cutoff, max_delay, beam)
    v = result.values
    physical = (v['jm'].value > 0 and v['nu'].value >= 0 and v['stiffness'].value > 0
                and v['payload'].value > 0)
    if replays and physical:
        result = method_error(data, result, damping_mode, max_delay, replays, seed)
    elif replays:
        result.warnings.append("the method's own error was not measured (no replay of a "
                               'non-physical arm): the standard errors are the HAC ones alone')
    result.warnings[:0] = identifiability_warnings(result.values)
    saturated = saturation_fraction(data.command, base.actuator.v_max)
    if saturated > SATURATION_WARN:
        motor = 'jm, nu, coulomb and ' + ('km' if result.anchor == 'payload' else 'payload')
        result.warnings.append(
            f'the command is at the amplifier limit ({base.actuator.v_max:g} V) in '
            f'{saturated:.0%} of the samples (a late or unstable loop limit-cycles): {motor} '
            'may be biased beyond their standard errors, whose method error the replays '
            "cannot measure on a saturated loop (shorten the loop's delay, or move slower)")
    return result


def saturation_fraction(command: Array, v_max: float) -> float:
    """Fraction of the samples whose command is at the amplifier's limit ``v_max`` (V)."""
    return float(np.mean(np.abs(command) >= v_max * (1.0 - 1e-6)))


def identifiability_warnings(values: dict[str, Estimate]) -> list[str]:
    """Warnings for values the record did not make identifiable, by their ``std``.

    A standard error above :data:`REL_STD_WARN` of the value, or damping ratio or Coulomb
    friction within two standard errors of 0.
    """
    out = []
    for key, est in values.items():
        if est.given or key in ('coulomb', 'damping', 'damping_ratio', 'gauge_offset'):
            continue
        if not est.std <= REL_STD_WARN * abs(est.value):
            out.append(f'{key} not identifiable from this excitation: {est.value:.4g} '
                       f'+- {est.std:.2g} (standard error above '
                       f'{REL_STD_WARN:.0%} of the value)')
    for key in ('damping_ratio', 'coulomb'):
        est = values[key]
        if not abs(est.value) > 2.0 * est.std:
            out.append(f'{key} not distinguishable from 0: {est.value:.3g} +- {est.std:.2g}')
    return out


def _delayed(command: Array, delay: int) -> Array:
    """``command`` (N,) applied ``delay`` samples late, its first value held before it."""
    return np.concatenate([np.full(delay, command[0]), command])[:len(command)]


def _replay_plant(result: IdentificationResult, damping_mode: str, dt: float
                  ) -> tuple[Array, Array, Array, float]:
    """The identified single-mass arm, link side, sampled with a zero-order hold.

    State ``x = [theta_m, theta_m', delta, delta']``; input ``[V, tau_c sgn(theta_m')]``:
    ``J theta_m'' = Km nr V - nu theta_m' - tau_c sgn(theta_m') - c delta`` (2.1)-(2.4) and
    ``delta'' = theta_m'' + xi_a theta_m' - xi delta' - w0^2 delta`` (2.63).  Returns the
    discrete ``Ad`` (4, 4), ``Bd`` (4, 2), the gauge row ``[0, 0, k_g, 0]`` and the offset.
    """
    from scipy.linalg import expm
    v = {k: e.value for k, e in result.values.items()}
    nr = result.base.actuator.nr
    j, nu, kk = v['jm'] * nr ** 2, v['nu'] * nr ** 2, v['km'] * nr
    c, w2, xi = v['stiffness'], v['natural_frequency'] ** 2, v['damping']
    xi_a = xi if damping_mode == 'absolute' else 0.0
    acc = np.array([0.0, -nu / j, -c / j, 0.0])            # theta_m'' per state
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1] = acc
    a[3] = acc + np.array([0.0, xi_a, -w2, -xi])
    b = np.array([[0.0, 0.0], [kk / j, -1.0 / j], [0.0, 0.0], [kk / j, -1.0 / j]])
    big = np.zeros((6, 6))
    big[:4, :4], big[:4, 4:] = a * dt, b * dt
    e = expm(big)
    return e[:4, :4], e[:4, 4:], np.array([0.0, 0.0, v['gauge_per_rad'], 0.0]), \
        v['gauge_offset']


def gauge_noise_std(gauge: Array, dt: float) -> float:
    """The gauge's white-noise standard deviation (V): Welch's median density above 0.6 fN.

    White noise of variance s^2 has the one-sided density s^2 / fN up to the Nyquist
    frequency fN; the median over the band's top 40 % is robust to a resonance in it.
    """
    from scipy.signal import welch
    fs = 1.0 / dt
    f, pxx = welch(gauge - np.mean(gauge), fs=fs, nperseg=min(len(gauge), 1024))
    top = f >= 0.3 * fs
    return float(math.sqrt(max(float(np.median(pxx[top])), 0.0) * 0.5 * fs))


FEEDBACK_EXPLAINED = 0.9
"""Fraction of the command's fast part (above :data:`FEEDBACK_HIGHPASS` of the sampling
frequency) a linear feedback of the encoder and gauge samples must explain for the replays
of :func:`method_error` to close that loop; under it they replay the command open-loop."""
FEEDBACK_HIGHPASS = 0.1
"""High-pass (fraction of the sampling frequency) that keeps the reference out of the
feedback fit of :func:`record_feedback`: the experiment's moves have no content there (at
0.025 the carbon experiment's 0.15 s moves still bent the PD's taps by 10 %)."""
FEEDBACK_GAUGE_GAIN = 0.01
"""The gauge's taps join :func:`record_feedback` only when they explain this much more of the
command's fast part (a fraction of its variance) than the encoder's alone."""


def record_feedback(data: ExperimentData, lags: int) -> tuple[Array, float]:
    """The controller's feedback the record shows: command on encoder and gauge samples.

    A digital controller that reads the encoder and the gauge answers each of their sample
    changes within its latency, by an FIR of ``lags`` taps on each
    (``V_k = ... + sum_j a_j theta_m[k-j] + b_j v_g[k-j]``; a motor PD with a backward
    difference velocity is two taps, ``-nr (Kpm + Kvm / T)`` and ``nr Kvm / T``).  Fitted by
    least squares on the high-passed signals (:data:`FEEDBACK_HIGHPASS`), where the
    reference has no content and the encoder's count changes do; the gauge's taps are kept
    only where they add :data:`FEEDBACK_GAUGE_GAIN` to what the encoder's explain.

    Parameters
    ----------
    data : ExperimentData
        The record.
    lags : int
        Taps per signal (>= 1): the controller's latency in samples plus its own length.

    Returns
    -------
    taps : ndarray, shape (2 lags,)
        ``a_0 .. a_{lags-1}`` (V/rad) then ``b_0 .. b_{lags-1}`` (V/V).
    explained : float
        Fraction of the high-passed command's variance the taps explain.
    """
    from scipy.signal import butter, sosfiltfilt
    dt = data.dt
    sos = butter(4, FEEDBACK_HIGHPASS / dt, 'high', fs=1.0 / dt, output='sos')
    n = len(data.t)
    edge = lags + int(round(0.1 / dt))
    if n < 2 * edge + 10 * lags:
        return np.zeros(2 * lags), 0.0
    cols = []
    for sig in (data.theta_m, data.gauge):
        fast = sosfiltfilt(sos, sig)
        cols += [np.concatenate([np.zeros(j), fast[:n - j]]) for j in range(lags)]
    x = np.column_stack(cols)[edge:n - edge]
    y = sosfiltfilt(sos, data.command)[edge:n - edge]
    var = float(np.var(y))
    if not var > 0.0:
        return np.zeros(2 * lags), 0.0
    # the encoder alone first; the gauge's taps only where they explain more of the command
    # (FEEDBACK_GAUGE_GAIN): on a loop that does not read the gauge they would fit nothing
    # (a noise-free gauge is a filtered copy of the encoder: collinear, taps of 1e4) and feed
    # the replays' gauge noise into their commands
    taps = np.zeros(2 * lags)
    taps[:lags] = np.linalg.lstsq(x[:, :lags], y, rcond=None)[0]
    rest = float(np.var(y - x[:, :lags] @ taps[:lags]))
    both = np.linalg.lstsq(x, y, rcond=None)[0]
    rest_both = float(np.var(y - x @ both))
    if rest_both < rest - FEEDBACK_GAUGE_GAIN * var:
        taps, rest = both, rest_both
    return taps, 1.0 - rest / var


def method_error(data: ExperimentData, result: IdentificationResult, damping_mode: str,
                 max_delay: int, replays: int = REPLAYS, seed: int = 0
                 ) -> IdentificationResult:
    """Add the method's own error to every standard error (a GUM type-B term).

    The HAC standard errors measure what the residual shows; the filters, the derivatives,
    the encoder's quantisation (correlated with the motion) and the delay search can also
    move an estimate, the same way on every record of the same experiment.  That error is
    measured here as GUM Supplement 1 and the parametric bootstrap do (Efron and Tibshirani,
    *An Introduction to the Bootstrap*, ch. 6 and 10): the identified arm
    (:func:`_replay_plant`) runs the experiment again ``replays`` times, each with the base's
    encoder quantisation at a random phase and gauge noise of the record's own level
    (:func:`gauge_noise_std`), and each replay is identified as the record was (same
    cut-offs, anchor, delay search).

    The experiment runs in closed loop (the motor PD holds the arm), and a loop around a
    quantised encoder chatters between counts, which dithers the quantiser: replayed
    open-loop, the same commands leave the quantisation error correlated with the beam's
    ringing (the chapter 4 arm: w0 -0.5 % in every replay against -0.05 % in the record).
    So each replay closes the record's own loop: its command is the record's plus the
    record's feedback (:func:`record_feedback`) of the differences between the replay's
    samples and the record's, applied with the identified delay.  When no linear feedback
    explains :data:`FEEDBACK_EXPLAINED` of the command's fast part, the commands are
    replayed open-loop (``method_error['feedback']`` says which).

    Replay ``i``'s error ``e_i`` against the arm it was made from has its own HAC standard
    error ``s_i``; what the replays' errors show beyond them,

        std_b^2 = max(0, mean(e_i^2) - mean(s_i^2)),

    is the method's own error, and ``std = hypot(std_a, std_b)``.  With 8 replays ``std_b``
    is known to about 25 % (its square to sqrt(2 / 8) = 50 %).  A record the replays'
    model does not fit (a second mode, a nonlinear beam: see the warnings) is not covered:
    the replays are single-mass.

    Parameters
    ----------
    data : ExperimentData
        The record ``result`` was identified from.
    result : IdentificationResult
        Its identification with the HAC standard errors alone.
    damping_mode : str, max_delay : int
        As given to :func:`identify`.
    replays : int
        Number of replays (>= 1).
    seed : int
        Seed of the replays' noise and encoder phases.

    Returns
    -------
    IdentificationResult
        ``result`` with every fitted value's ``std`` widened and ``std_a``, ``std_b`` set;
        ``method_error`` holds the replays' count, noise level, feedback and mean errors.
    """
    dt = data.dt
    n = len(data.t)
    ad, bd, row, offset = _replay_plant(result, damping_mode, dt)
    v = {k: e.value for k, e in result.values.items()}
    nr = result.base.actuator.nr
    # Coulomb friction as the platform file keeps it (COULOMB_SIGMAS), with the sign of the
    # record's own filtered velocity where the motor moves (the regression's samples): a
    # sign of the simulated velocity would chatter at rest and dither the encoder
    fc_m = result.values['coulomb']
    tau_c = fc_m.value * nr if abs(fc_m.value) > COULOMB_SIGMAS * fc_m.std else 0.0
    vel = _d(_lowpass(data.theta_m, result.fit['motor']['cutoff'], dt), dt)
    friction = tau_c * np.sign(vel) * (np.abs(vel) > 0.05 * np.max(np.abs(vel)))
    delay = int(result.fit['motor']['delay'])
    q = result.base.sensors.encoder_resolution
    x0 = np.array([data.theta_m[0], 0.0, (data.gauge[0] - offset) / v['gauge_per_rad'], 0.0])
    # the record's own noise: what the identified arm does not explain, at high frequency
    # (the arm driven open-loop by the record's commands: the noise band is far above the
    # motion's, so the small drift of an open-loop run does not reach it)
    from scipy.signal import dlsim
    _, clean, _ = dlsim((ad, bd, row[None, :], np.zeros((1, 2)), dt),
                        np.column_stack([_delayed(data.command, delay), friction]), x0=x0)
    sigma = gauge_noise_std(data.gauge - (clean[:, 0] + offset), dt)
    lags = max_delay + 2
    taps, explained = record_feedback(data, lags)
    closed = explained >= FEEDBACK_EXPLAINED
    if not closed:
        taps = np.zeros(2 * lags)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, q, replays) if q > 0.0 else np.zeros(replays)
    noise = sigma * rng.standard_normal((n, replays))
    # all replays at once: state (4, R); the record's commands plus the record's feedback
    # of the replay's samples against the record's
    x = np.repeat(x0[:, None], replays, axis=1)
    theta = np.empty((n, replays))
    gauge = np.empty((n, replays))
    command = np.empty((n, replays))
    d_th = np.zeros((lags, replays))                   # newest first
    d_g = np.zeros((lags, replays))
    a_th, a_g = taps[:lags, None], taps[lags:, None]
    for k in range(n):
        th = x[0] - phase
        if q > 0.0:
            th = q * np.round(th / q)
        theta[k] = th + phase
        gauge[k] = row @ x + offset + noise[k]
        d_th = np.roll(d_th, 1, axis=0)
        d_g = np.roll(d_g, 1, axis=0)
        d_th[0] = theta[k] - data.theta_m[k]
        d_g[0] = gauge[k] - data.gauge[k]
        command[k] = data.command[k] + np.sum(a_th * d_th + a_g * d_g, axis=0)
        u = command[k - delay] if k >= delay else command[0]
        x = ad @ x + bd[:, :1] * u + bd[:, 1:] * friction[k]
    anchor = v['payload'] if result.anchor == 'payload' else None
    errors: dict[str, list[tuple[float, float]]] = {}
    refused: list[str] = []
    for i in range(replays):
        if not np.max(np.abs(theta[:, i] - data.theta_m)) <= np.ptp(data.theta_m):
            refused.append("the replay left the record: the record's feedback does not hold "
                           'the identified arm')
            continue
        try:
            again = _fit(ExperimentData(data.t, theta[:, i], gauge[:, i], command[:, i]),
                         result.base, anchor, damping_mode, result.fit['link']['cutoff'],
                         result.fit['motor']['cutoff'], max_delay, result.beam)
        except ValueError as exc:              # ConfigError, InfeasibleError
            refused.append(str(exc))
            continue
        for key, est in again.values.items():
            if not est.given:
                errors.setdefault(key, []).append((est.value - v[key], est.std))
    values = dict(result.values)
    mean_error = {}
    for key, pairs in errors.items():
        e, s = np.array(pairs).T
        std_b = math.sqrt(max(0.0, float(np.mean(e ** 2) - np.mean(s ** 2))))
        est = values[key]
        values[key] = Estimate(est.value, math.hypot(est.std, std_b), False, est.std, std_b)
        mean_error[key] = float(np.mean(e))
    measured = {'replays': replays - len(refused), 'seed': seed, 'gauge_noise_std': sigma,
                'feedback': 'closed' if closed else 'open-loop',
                'feedback_explained': explained, 'mean_error': mean_error}
    warnings = list(result.warnings)
    if refused:
        warnings.append(f'{len(refused)} of {replays} replays of the identified arm could not be '
                        f"identified ({refused[0]}): the method's own error is measured on "
                        f'{replays - len(refused)}' + ('' if len(refused) < replays else
                                                       ' (none: the HAC standard errors alone)'))
    return dataclasses.replace(result, values=values, warnings=warnings,
                               method_error=measured)


def _fit(data: ExperimentData, base: Platform, payload: float | None, damping_mode: str,
         cutoff: float | None, motor_cutoff: float | None, max_delay: int,
         beam: str) -> IdentificationResult:
    if beam not in BEAMS:
        raise ConfigError(f'must be one of {", ".join(BEAMS)}, got {beam!r}', key='beam')
    if damping_mode not in ('absolute', 'relative'):
        raise ConfigError(f"must be 'absolute' or 'relative', got {damping_mode!r}",
                          key='damping_mode')
    dt = data.dt
    fs = 1.0 / dt
    nyq = 0.5 * fs
    limit = int(round(MAX_DELAY_S / dt))
    if isinstance(max_delay, bool) or not isinstance(max_delay, int) or not \
            0 <= max_delay <= limit:
        raise ConfigError(f'must be an integer in [0, {limit}] samples ({MAX_DELAY_S:g} s at '
                          f'{dt:g} s: a command older than the watchdog never drives the arm), '
                          f'got {max_delay!r}', key='max_delay')
    span = float(np.ptp(data.theta_m))
    if not span > 10.0 * max(base.sensors.encoder_resolution, 1e-9):
        raise InfeasibleError('identification motor fit',
                              f'the motor did not move (its angle spans {span:.3g} rad, under '
                              '10 encoder counts): the experiment must include motor moves')
    ell = base.link.length
    nr = base.actuator.nr
    beam_mass = base.link.mass if beam == 'distributed' else 0.0
    warnings: list[str] = []
    from scipy.signal import welch
    g0 = data.gauge - np.mean(data.gauge)
    f, pxx = welch(g0, fs=fs, nperseg=min(len(g0), int(round(8.0 * fs))))
    band = f > 0.2
    f_peak = float(f[band][np.argmax(pxx[band])]) if np.any(band) else 1.0
    modes = resonances(f, pxx)
    usable = [r for r in modes if max(2.0, 3.0 * r['frequency']) < 0.8 * nyq]
    if cutoff is None and usable and max(2.0, 3.0 * f_peak) >= 0.8 * nyq:
        # the strongest vibration is too fast for the fit: a higher mode dominates the
        # gauge (it sees the root's curvature); fit the strongest resonance the fit can use
        # (the first mode, on the records measured)
        f_peak = usable[0]['frequency']
    fc = positive(cutoff, 'cutoff') if cutoff is not None else max(2.0, 3.0 * f_peak)
    eiv = float('nan')
    if motor_cutoff is None:
        motor_cutoff, eiv = motor_cutoff_for(data.theta_m, dt, base.sensors.encoder_resolution)
        if eiv > EIV_BOUND:
            warnings.append(f'the encoder quantisation is {eiv:.2g} of the acceleration '
                            f'variance even at {motor_cutoff:g} Hz: jm, nu and coulomb may be '
                            'biased by about that fraction and more (move faster or farther)')
    positive(motor_cutoff, 'motor_cutoff')
    if cutoff is None and fc >= 0.8 * nyq:
        raise InfeasibleError('identification link fit',
                              f'no beam vibration in the record: the gauge signal peaks at '
                              f'{f_peak:.3g} Hz, so the link fit would low-pass at {fc:.3g} Hz, '
                              f'above 0.8 of the Nyquist frequency {nyq:g} Hz; the experiment '
                              'must include rests in which the beam rings')
    if fc >= 0.8 * nyq or motor_cutoff >= 0.8 * nyq:
        raise ConfigError(f'must be below 0.8 of the Nyquist frequency {nyq:g} Hz, got '
                          f'{max(fc, motor_cutoff):g} Hz', key='cutoff')
    trim = int(round(3.0 / (min(fc, motor_cutoff) * dt)))
    keep = slice(trim, len(data.t) - trim)
    if len(data.t) - 2 * trim < 100:
        raise ConfigError(f'too short: {len(data.t)} samples, the filters need '
                          f'{2 * trim + 100}', key='t')

    # link regression: v_g'' = k theta_m'' + k xi_a theta_m' - xi v_g' - w0^2 v_g + w0^2 o
    th = _lowpass(data.theta_m, fc, dt)
    vg = _lowpass(data.gauge, fc, dt)
    th1, vg1 = _d(th, dt), _d(vg, dt)
    th2, vg2 = _d(th1, dt), _d(vg1, dt)
    cols = [th2, vg1, vg, np.ones_like(vg)]
    if damping_mode == 'absolute':
        cols.insert(1, th1)
    xl = np.column_stack(cols)[keep]
    lags = int(round(3.0 / (fc * dt)))
    bl, cl, fit_link = hac_regression(xl, vg2[keep], lags)
    sig = float(np.var(th2[keep]))
    eiv_link = (base.sensors.encoder_resolution ** 2 / 12.0 * _noise_gain(fc, dt, 2) / sig
                if sig > 0 else float('inf'))
    if eiv_link > EIV_BOUND:
        warnings.append(f'the encoder quantisation is {eiv_link:.2g} of the acceleration '
                        f'variance at {fc:.3g} Hz: natural_frequency, damping_ratio, '
                        'gauge_per_rad, stiffness and payload may be biased (move farther)')
    i_vg1, i_vg, i_one = (2, 3, 4) if damping_mode == 'absolute' else (1, 2, 3)
    k_g, s_k = float(bl[0]), float(math.sqrt(cl[0, 0]))
    w2, s_w2 = -float(bl[i_vg]), float(math.sqrt(cl[i_vg, i_vg]))
    xi, s_xi = -float(bl[i_vg1]), float(math.sqrt(cl[i_vg1, i_vg1]))
    if not w2 > 0 or k_g == 0:
        raise InfeasibleError('identification link fit',
                              f'no beam vibration in the record (w0^2 = {w2:.3g}, '
                              f'volts per rad = {k_g:.3g}): the experiment must include rests '
                              'in which the beam rings')
    w0 = math.sqrt(w2)
    s_w0 = s_w2 / (2.0 * w0)
    offset = float(bl[i_one]) / w2
    s_off = math.hypot(math.sqrt(cl[i_one, i_one]) / w2, offset * s_w2 / w2)
    zeta = xi / (2.0 * w0)
    s_zeta = math.hypot(s_xi / (2.0 * w0), zeta * s_w0 / w0)       # first order
    for r in modes:
        if r['frequency'] > fc and r['power'] >= SECOND_MODE_POWER:
            warnings.append(
                f"the gauge rings at {r['frequency']:.3g} Hz too, with {r['power']:.0%} of its "
                f"power, above the link fit's {fc:.3g} Hz low-pass: a mode the single-mass "
                f'model leaves out (its values describe the one at {w0 / (2 * math.pi):.3g} '
                f"Hz; a controller designed from them does not see the {r['frequency']:.3g} "
                'Hz one)')
    linear = linearity_check(xl, vg2[keep], lags, i_vg, (vg - offset)[keep] / k_g,
                             vg1[keep] / (k_g * w0))
    if abs(linear['cubic_t']) > NONLINEAR_T:
        warnings.append(
            'the beam is not linear: a cubic stiffness term in the link equation is '
            f"{abs(linear['cubic_t']):.1f} standard errors from 0 (> {NONLINEAR_T:g}); "
            f"fitted apart, w0 is {linear['low']:.4g} +- {linear['low_std']:.2g} rad/s on "
            f"the deflections under {linear['split']:.3g} rad and {linear['high']:.4g} +- "
            f"{linear['high_std']:.2g} above: natural_frequency, damping_ratio, stiffness and "
            "payload average over the record's amplitudes (move less: a smaller "
            'reference.amplitude keeps the beam in its linear range)')

    # motor regression: Km nr V = J theta_m'' + nu theta_m' + tau_c sgn(theta_m') + c delta
    thm = _lowpass(data.theta_m, motor_cutoff, dt)
    gv = _lowpass(data.gauge, motor_cutoff, dt) - offset       # volts, G_coup = b gv
    thm1 = _d(thm, dt)
    thm2 = _d(thm1, dt)
    moving = np.zeros(len(thm1), dtype=bool)
    moving[keep] = True
    moving &= np.abs(thm1) > 0.05 * np.max(np.abs(thm1[keep]))
    n_moving = int(np.sum(moving))
    if n_moving < 50:
        raise InfeasibleError('identification motor fit',
                              f'the motor moved in {n_moving} samples: the experiment must '
                              'include motor moves')
    sgn = np.sign(thm1)
    lags_m = int(round(3.0 / (motor_cutoff * dt)))
    values: dict[str, Estimate] = {}
    length2 = ell * ell
    rel_k = s_k / abs(k_g)

    def shifted(delay: int) -> Array:
        return _lowpass(zoh_at_samples(_delayed(data.command, delay)), motor_cutoff, dt)

    beyond = [False]

    def best_delay(fit_one: Any) -> tuple[int, Any]:
        best: tuple[int, Any] | None = None
        for delay in range(max_delay + 1):
            out = fit_one(shifted(delay))
            if best is None or out[2] > best[1][2]:
                best = (delay, out)
        assert best is not None
        # best at the limit: a peak there, or a longer delay than was searched (the fit
        # still improving one sample further)
        if 0 < max_delay == best[0] and fit_one(shifted(max_delay + 1))[2] > best[1][2]:
            beyond[0] = True
        return best
    if payload is None:
        # Km nr V = J theta_m'' + nu theta_m' + tau_c sgn + b gv, b = c / k_g (N m per V)
        anchor = 'km'
        kk = base.actuator.km * nr
        xm = np.column_stack([thm2, thm1, sgn, gv])[moving]
        delay, (bm, cm, fit_motor) = best_delay(
            lambda vm: hac_regression(xm, kk * vm[moving], lags_m))
        j_l, nu_l, tc_l, b = (float(v) for v in bm)
        s_j, s_nu, s_tc, s_b = (float(v) for v in np.sqrt(np.diag(cm)))
        c = b * k_g
        s_c = abs(c) * math.hypot(s_b / b, rel_k)
        values['km'] = Estimate(base.actuator.km, 0.0, given=True)
        m_eff = c / (w2 * length2)
        s_m = abs(m_eff) * math.hypot(s_c / c, s_w2 / w2)
        m = m_eff
        if beam_mass > 0.0 and c > 0.0 and m_eff > 0.0:
            m = tip_mass_for(c, beam_mass, ell, w0)
        # m_eff - m (the beam's participating mass) hardly moves with c and w0: the
        # tip mass carries the effective mass's standard error
        values['payload'] = Estimate(m, s_m)
        values['effective_payload'] = Estimate(m_eff, s_m)
    else:
        # c = w0^2 m l^2 (2.41); b gv = Km nr V - J theta_m'' - nu theta_m' - tau_c sgn
        anchor = 'payload'
        m = positive(payload, 'payload')
        c = w2 * m * length2                          # (2.41): massless beam
        if beam_mass > 0.0:
            # omega scales as sqrt(E Iz) at fixed masses: the c whose beam rings at w0
            c *= (w0 / clamped_frequency(c, beam_mass, ell, m)) ** 2
        m_eff = c / (w2 * length2)
        s_c = s_w2 * m_eff * length2
        b = c / k_g
        s_b = abs(b) * math.hypot(s_c / c, rel_k)
        delay, (bm, cm, fit_motor) = best_delay(lambda vm: hac_regression(
            np.column_stack([vm, -thm2, -thm1, -sgn])[moving], b * gv[moving], lags_m))
        kk, j_l, nu_l, tc_l = (float(v) for v in bm)
        rel_b = s_b / abs(b)
        # every coefficient scales with b: its relative error adds in quadrature
        s_kk, s_j, s_nu, s_tc = (math.hypot(float(sd), abs(v) * rel_b)
                                 for sd, v in zip(np.sqrt(np.diag(cm)), (kk, j_l, nu_l, tc_l)))
        values['km'] = Estimate(kk / nr, s_kk / nr)
        values['payload'] = Estimate(m, 0.0, given=True)
        values['effective_payload'] = Estimate(m_eff, s_w2 / w2 * m_eff)
    notes = []
    if beam_mass > 0.0:
        read = ('payload: the tip mass that, on' if anchor == 'km' else
                'stiffness: the one at which the weighed tip mass, on')
        notes.append(f'{read} a distributed beam of {beam_mass * 1e3:.4g} g (the base '
                     f'platform {base.name}: link density x area x length), rings at the '
                     'identified frequency in the clamped first mode; the single-mass (2.41) '
                     f'effective payload is {m_eff * 1e3:.4g} g ({(m_eff - m) * 1e3:+.3g} g, '
                     f'{(m_eff - m) / beam_mass:.3f} m_b); --beam massless reads the '
                     'single-mass model instead')
    else:
        notes.append('payload: the single-mass (2.41) effective payload (a massless beam: '
                     '--beam massless, or a base link without mass)')
    values['natural_frequency'] = Estimate(w0, s_w0)
    values['damping_ratio'] = Estimate(zeta, s_zeta)
    values['damping'] = Estimate(xi, s_xi)
    values['stiffness'] = Estimate(c, s_c)
    values['jm'] = Estimate(j_l / nr ** 2, s_j / nr ** 2)
    values['nu'] = Estimate(nu_l / nr ** 2, s_nu / nr ** 2)
    values['coulomb'] = Estimate(tc_l / nr, s_tc / nr)
    values['gauge_gain'] = Estimate(1.0 / b, s_b / b ** 2)
    values['gauge_per_rad'] = Estimate(k_g, s_k)
    values['gauge_offset'] = Estimate(offset, s_off)
    if values['jm'].value <= 0 or values['nu'].value < 0 or c <= 0 or m <= 0:
        warnings.append('a physical parameter came out non-positive (jm, nu, stiffness or '
                        'payload): the fit does not describe this record')
    if beyond[0]:
        warnings.append(f'the command delay is longer than max_delay ({max_delay} samples): '
                        f'the motor fit still improves at {max_delay + 1}; jm, nu, km and the '
                        'payload are biased (raise max_delay)')
    fit = {'link': {'fit_percent': fit_link, 'samples': int(xl.shape[0]), 'cutoff': fc,
                    'quantisation_ratio': eiv_link, 'linearity': linear,
                    'resonances': modes},
           'motor': {'fit_percent': fit_motor, 'samples': n_moving, 'cutoff': motor_cutoff,
                     'quantisation_ratio': eiv, 'delay': delay,
                     'delay_beyond_limit': beyond[0]}}
    for name, d in fit.items():
        d['independent_samples'] = d['samples'] * 2.0 * d['cutoff'] * dt
    names = {'link': 'natural_frequency, damping_ratio, gauge_per_rad, stiffness, payload',
             'motor': 'jm, nu, coulomb, km, stiffness, payload, gauge_gain'}
    for name, d in fit.items():
        if not d['fit_percent'] > FIT_WARN:
            warnings.append(f'{name} equation explains the record poorly (fit '
                            f"{d['fit_percent']:.1f} % < {FIT_WARN:g} %): {names[name]} are not "
                            'reliable')
        if not d['independent_samples'] >= MIN_INDEPENDENT:
            warnings.append(f"{name} equation fitted on {d['independent_samples']:.0f} "
                            f'independent samples (< {MIN_INDEPENDENT}: the record is short for '
                            f"its {d['cutoff']:.3g} Hz low-pass): {names[name]} are not reliable")
    return IdentificationResult(values, fit, warnings, anchor, base, notes, beam)


def identified_platform(result: IdentificationResult, name: str, source: str = ''
                        ) -> dict[str, Any]:
    """The platform mapping (format of ``config/platforms``) of an identification.

    The link keeps the base's length, second moment Iz and diameter; its Young's modulus
    becomes ``E = c l / (3 Iz)`` (2.38).  The amplifier gain is set so that the gauge
    constant the file implies, ``G_amp V_exc GF d / (4 E Iz)``, equals the identified volts
    per N m.  The payload range is the base's, widened to hold the identified payload.
    Coulomb friction is written only above :data:`COULOMB_SIGMAS` standard errors, else 0.
    ``km_thesis`` (the controllers' design constant of ``km: thesis``) is the base's.
    ``identification`` keeps every value with its standard error and the warnings.
    """
    base = result.base
    v = {k: e.value for k, e in result.values.items()}
    link, sens, act = base.link, base.sensors, base.actuator
    ei = v['stiffness'] * link.length / 3.0
    e_mod = ei / link.iz
    amp = (v['gauge_gain'] * 4.0 * ei
           / (sens.bridge_excitation * sens.gauge_factor * link.diameter))
    m = v['payload']
    fc = result.values['coulomb']
    # friction only where the record shows it (COULOMB_SIGMAS standard errors above 0)
    coulomb = fc.value if fc.value > COULOMB_SIGMAS * fc.std else 0.0
    out: dict[str, Any] = {
        'name': name,
        'description': f'identified by flexarm identify on base platform {base.name}',
        'source': source or 'flexarm identify',
        # km_thesis: the base's design constant, what ``km: thesis`` scenarios read
        'actuator': {'jm': v['jm'], 'nu': max(v['nu'], 0.0), 'km': v['km'],
                     'km_thesis': act.km_thesis, 'nr': act.nr, 'v_max': act.v_max,
                     'coulomb': coulomb},
        'link': {'youngs_modulus': e_mod, 'iz': link.iz, 'length': link.length,
                 'mass': link.mass, 'diameter': link.diameter},
        'payload': {'nominal': m, 'min': min(base.payload.min, m),
                    'max': max(base.payload.max, m), 'inertia': base.payload.inertia},
        'sensors': {'encoder_resolution': sens.encoder_resolution,
                    'gauge_factor': sens.gauge_factor,
                    'bridge_excitation': sens.bridge_excitation, 'amplifier_gain': amp,
                    'strain_noise_std': sens.strain_noise_std},
        'limits': {'motor_angle': base.limits.motor_angle,
                   'deflection': base.limits.deflection,
                   'saturation_time': base.limits.saturation_time},
        'identification': {**{k: e.as_dict() for k, e in result.values.items()},
                           'anchor': result.anchor, 'beam': result.beam,
                           'fit': result.as_dict()['fit'], 'notes': list(result.notes),
                           'warnings': list(result.warnings),
                           'method_error': result.method_error},
    }
    if link.yield_strength:
        out['link']['yield_strength'] = link.yield_strength
    return out
