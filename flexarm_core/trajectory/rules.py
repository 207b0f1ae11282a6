"""Constrained 4th-order polynomial trajectories, section 3.3, eq. (3.15)-(3.31).

The family (3.15) is a rest-to-rest move of 12 polynomial segments defined by the maximum
acceleration alphaM (rad/s^2), the maximum snap deltaM (rad/s^4), the move theta_f (rad)
and its duration t_f (s).  With Tm = sqrt(alphaM / deltaM) (3.16),

    Tma = (t_f/2 - 3 Tm) - sqrt((t_f/2 - Tm)^2 - theta_f / alphaM)        (3.17)
    Tmb = t_f/2 - 4 Tm - Tma                                               (3.18)

(THESIS-NOTES: the printed "+ Tma" of (3.18) is a sign error) and the segment durations
Tm, Tm, Tma, Tm, Tm, Tmb | Tmb, Tm, Tm, Tma, Tm, Tm with snaps
+d, -d, 0, -d, +d, 0 | 0, -d, +d, 0, +d, -d.  Velocity and jerk are even about t_f/2,
acceleration and snap odd.

Kinematic feasibility (section 3.3.4), as lower bounds on deltaM for a given alphaM:

* (3.19) 8 Tm <= t_f:           deltaM >= 64 alphaM / t_f^2
* (3.20) Tma >= 0:              deltaM >= alphaM / (t_f/8 - sqrt(t_f^2/64 - theta_f/(8 alphaM)))^2
                                (binds for alphaM >= 8 theta_f / t_f^2)
* (3.21) Tma real:              deltaM >= alphaM / (t_f/2 - sqrt(theta_f/alphaM))^2
* (3.22) Tmb >= 0:              deltaM >= alphaM t_f^2 / (t_f^2/4 - theta_f/alphaM)^2
* (3.23) bang-bang asymptote:   alphaM > 4 theta_f / t_f^2

Physical limits (section 3.3.5): link material (3.25) metal alphaM <= sigma_e Iz/(m l^2 y_M),
(3.26) composite alphaM <= c dtheta_M / (m l^2); and the command (3.27)

    V(t) = nr / (Km w0^2) (Jm theta'''' + nu theta''' + Jm w0^2 theta'' + nu w0^2 theta'),

Jm, nu motor side (THESIS-NOTES: one factor nr), whose maximum over the move must not exceed
the trajectory budget Vt; (3.28) gives it at the segment changes t1..t5.  The largest deltaM
meeting it, deltaM_max(alphaM), closes the feasibility region (Fig. 3.7).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq, minimize_scalar

from flexarm_core.errors import FlexarmError, InfeasibleError
from flexarm_core.validate import as_float, non_negative, positive

Array = NDArray[np.float64]

SNAP_SIGNS = np.array([1, -1, 0, -1, 1, 0, 0, -1, 1, 0, 1, -1], dtype=float)


def timing(alpha: float, delta: float, theta_f: float,
           t_f: float) -> tuple[float, float, float]:
    """Return (Tm, Tma, Tmb) of (3.16)-(3.18), checking (3.19)-(3.23).

    Raises
    ------
    InfeasibleError
        Naming the violated constraint and its bound.
    """
    alpha = positive(alpha, 'alpha')
    delta = positive(delta, 'delta')
    t_f = positive(t_f, 't_f')
    dist = abs(as_float(theta_f, 'theta_f'))
    if dist == 0:
        raise InfeasibleError('theta_f != 0', 'a move of 0 rad needs no trajectory')
    bb = 4 * dist / t_f ** 2
    if alpha <= bb * (1 + 1e-12):
        raise InfeasibleError('(3.23) bang-bang asymptote',
                              f'alphaM = {alpha:g} rad/s^2 must exceed 4 theta_f / t_f^2 = '
                              f'{bb:g} rad/s^2')
    lo = delta_lower_bounds(alpha, dist, t_f)
    name, bound = max(lo.items(), key=lambda kv: kv[1])
    if delta < bound * (1 - 1e-9):
        raise InfeasibleError(name, f'deltaM = {delta:g} rad/s^4 is below {bound:.6g} '
                              f'rad/s^4 at alphaM = {alpha:g} rad/s^2')
    tm = math.sqrt(alpha / delta)
    rad = max((t_f / 2 - tm) ** 2 - dist / alpha, 0.0)
    tma = max((t_f / 2 - 3 * tm) - math.sqrt(rad), 0.0)
    tmb = max(t_f / 2 - 4 * tm - tma, 0.0)
    return tm, tma, tmb


def delta_lower_bounds(alpha: float, theta_f: float, t_f: float) -> dict[str, float]:
    """Kinematic lower bounds on deltaM (rad/s^4) at ``alpha``, keyed by constraint name."""
    out = {'(3.19) 8 Tm <= t_f': 64 * alpha / t_f ** 2}
    disc = t_f ** 2 / 64 - theta_f / (8 * alpha)
    if disc >= 0:
        out['(3.20) Tma >= 0'] = alpha / (t_f / 8 - math.sqrt(disc)) ** 2
    root = t_f / 2 - math.sqrt(theta_f / alpha)
    out['(3.21) Tma real'] = alpha / root ** 2 if root > 0 else math.inf
    den = t_f ** 2 / 4 - theta_f / alpha
    out['(3.22) Tmb >= 0'] = alpha * t_f ** 2 / den ** 2 if den > 0 else math.inf
    return out


def delta_min(alpha: float, theta_f: float, t_f: float) -> tuple[float, str]:
    """Smallest admissible deltaM at ``alpha`` and the constraint that sets it."""
    lo = delta_lower_bounds(alpha, abs(theta_f), t_f)
    name, bound = max(lo.items(), key=lambda kv: kv[1])
    return bound, name


@dataclass(frozen=True)
class PolynomialTrajectory:
    """The 12-segment trajectory, with analytic derivatives up to the snap.

    Attributes
    ----------
    alpha, delta : float
        alphaM (rad/s^2) and deltaM (rad/s^4).
    theta_f : float
        Signed move (rad); the path goes from ``start`` to ``start + theta_f``.
    t_f : float
        Duration (s).
    start : float
        Initial angle (rad).
    t0 : float
        Start time (s).
    """

    alpha: float
    delta: float
    theta_f: float
    t_f: float
    start: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        tm, tma, tmb = timing(self.alpha, self.delta, self.theta_f, self.t_f)
        non_negative(self.t0, 't0')
        durations = np.array([tm, tm, tma, tm, tm, tmb, tmb, tm, tm, tma, tm, tm])
        sgn = math.copysign(1.0, self.theta_f)
        snaps = SNAP_SIGNS * self.delta * sgn
        starts = np.zeros((12, 4))    # position, velocity, acceleration, jerk at segment start
        state = np.array([self.start, 0.0, 0.0, 0.0])
        for i in range(12):
            starts[i] = state
            state = _advance(state, snaps[i], durations[i])
        object.__setattr__(self, '_durations', durations)
        object.__setattr__(self, '_times', np.concatenate([[0.0], np.cumsum(durations)]))
        object.__setattr__(self, '_snaps', snaps)
        object.__setattr__(self, '_starts', starts)
        object.__setattr__(self, '_end_state', state)
        # the same tables as floats, for one time at a time (a node's 2 ms callback)
        object.__setattr__(self, '_lists', (self._times.tolist(),  # type: ignore[attr-defined]
                                            snaps.tolist(), starts.tolist()))

    @property
    def target(self) -> float:
        """Final angle (rad)."""
        return self.start + self.theta_f

    @property
    def end_time(self) -> float:
        """t0 + t_f (s)."""
        return self.t0 + self.t_f

    @property
    def segment_times(self) -> Array:
        """t_0 = 0, t_1, ..., t_12 = t_f relative to t0 (s)."""
        return self._times.copy()  # type: ignore[attr-defined]

    @property
    def breakpoints(self) -> Array:
        """Absolute times of the segment changes (s), where the snap jumps."""
        return self._times + self.t0  # type: ignore[attr-defined]

    @property
    def timing(self) -> tuple[float, float, float]:
        """(Tm, Tma, Tmb) (s)."""
        d = self._durations  # type: ignore[attr-defined]
        return float(d[0]), float(d[2]), float(d[5])

    def derivatives(self, t: ArrayLike) -> Array:
        """Position, velocity, acceleration, jerk, snap at ``t`` (s), shape ``(..., 5)``.

        Constant ``start`` before t0 and ``target`` after t0 + t_f.
        """
        if isinstance(t, float):
            return self._derivatives_at(t)
        tt = np.asarray(t, dtype=float) - self.t0
        times = self._times  # type: ignore[attr-defined]
        idx = np.clip(np.searchsorted(times, tt, side='right') - 1, 0, 11)
        tau = np.clip(tt - times[idx], 0.0, None)
        s = self._snaps[idx]  # type: ignore[attr-defined]
        p0, v0, a0, j0 = (self._starts[idx, k] for k in range(4))  # type: ignore[attr-defined]
        out = np.empty(tt.shape + (5,))
        out[..., 0] = p0 + v0 * tau + a0 * tau ** 2 / 2 + j0 * tau ** 3 / 6 + s * tau ** 4 / 24
        out[..., 1] = v0 + a0 * tau + j0 * tau ** 2 / 2 + s * tau ** 3 / 6
        out[..., 2] = a0 + j0 * tau + s * tau ** 2 / 2
        out[..., 3] = j0 + s * tau
        out[..., 4] = s
        before = tt < 0
        after = tt >= self.t_f
        out[before] = [self.start, 0, 0, 0, 0]
        out[after] = [self.target, 0, 0, 0, 0]
        return out

    def _derivatives_at(self, t: float) -> Array:
        """Derivatives at one float time.

        :meth:`derivatives` at one time, on floats: the same formulas in the same order
        (equal to the array path within 1e-16), about 50x faster for a scalar.
        """
        tt = t - self.t0
        if tt < 0:
            return np.array([self.start, 0.0, 0.0, 0.0, 0.0])
        if tt >= self.t_f:
            return np.array([self.target, 0.0, 0.0, 0.0, 0.0])
        times, snaps, starts = self._lists  # type: ignore[attr-defined]
        idx = min(max(bisect.bisect_right(times, tt) - 1, 0), 11)
        tau = max(tt - times[idx], 0.0)
        sn = snaps[idx]
        p0, v0, a0, j0 = starts[idx][:4]
        return np.array([
            p0 + v0 * tau + a0 * tau ** 2 / 2 + j0 * tau ** 3 / 6 + sn * tau ** 4 / 24,
            v0 + a0 * tau + j0 * tau ** 2 / 2 + sn * tau ** 3 / 6,
            a0 + j0 * tau + sn * tau ** 2 / 2,
            j0 + sn * tau,
            sn])


def _advance(state: Array, snap: float, dur: float) -> Array:
    p, v, a, j = state
    return np.array([p + v * dur + a * dur ** 2 / 2 + j * dur ** 3 / 6 + snap * dur ** 4 / 24,
                     v + a * dur + j * dur ** 2 / 2 + snap * dur ** 3 / 6,
                     a + j * dur + snap * dur ** 2 / 2,
                     j + snap * dur])


# ----------------------------------------------------------------------------------------
# physical limits

@dataclass(frozen=True)
class ArmLimits:
    """What the physical limits of section 3.3.5 need.

    Attributes
    ----------
    jm, nu : float
        Motor-side inertia (kg m^2) and viscous friction (N m s).
    km : float
        Motor constant used for the budget (N m/V).
    nr : float
        Gear ratio.
    omega0 : float
        Natural frequency of the single-mass model (rad/s) (2.41).
    vt : float
        Command budget for the trajectory (V).
    alpha_material : float
        Material acceleration limit (rad/s^2) from (3.25) or (3.26).
    """

    jm: float
    nu: float
    km: float
    nr: float
    omega0: float
    vt: float
    alpha_material: float

    @classmethod
    def for_platform(cls, platform: Any, payload: float, vt: float | None = None,
                     km: float | None = None, dtheta_max: float = 0.2) -> 'ArmLimits':
        """Limits of a platform at a payload; ``vt`` defaults to 60 % of the command range."""
        act = platform.actuator
        v = 0.6 * act.v_max if vt is None else positive(vt, 'vt')
        return cls(act.jm, act.nu, act.km if km is None else positive(km, 'km'), act.nr,
                   platform.omega0(payload), v, material_limit(platform, payload, dtheta_max))


def material_limit(platform: Any, payload: float, dtheta_max: float = 0.2) -> float:
    """Acceleration limit of the link (rad/s^2).

    Metal (``yield_strength`` given): (3.25) alphaM = sigma_e Iz / (m l^2 y_M), y_M the outer
    radius.  Composite: (3.26) alphaM = c dtheta_M / (m l^2), dtheta_M = 0.2 rad (the large
    deflection limit).  THESIS-NOTES: (3.26) at 60.82 g gives 10.65 rad/s^2; the thesis
    prints 21.65, which nothing obvious reproduces.
    """
    link = platform.link
    ml2 = positive(payload, 'payload') * link.length ** 2
    if link.yield_strength > 0:
        return link.yield_strength * link.iz / (ml2 * link.diameter / 2)
    return link.stiffness * positive(dtheta_max, 'dtheta_max') / ml2


def voltage(traj: PolynomialTrajectory, lim: ArmLimits, t: ArrayLike) -> Array:
    """Command along the trajectory (V), eq. (3.27)."""
    d = traj.derivatives(t)
    w2 = lim.omega0 ** 2
    return lim.nr / (lim.km * w2) * (lim.jm * d[..., 4] + lim.nu * d[..., 3]
                                     + lim.jm * w2 * d[..., 2] + lim.nu * w2 * d[..., 1])


def voltage_at_changes(traj: PolynomialTrajectory, lim: ArmLimits) -> Array:
    """(3.28): V at t1..t5 (the end of segments 1-5, left limits), shape (5,)."""
    times = traj.segment_times[1:6] + traj.t0
    return voltage(traj, lim, times - 1e-12)


def peak_voltage(traj: PolynomialTrajectory, lim: ArmLimits, points: int = 64) -> float:
    """max |V(t)| over the move (V): segment ends (both sides) and a dense grid inside."""
    times = traj.segment_times + traj.t0
    grid = [np.linspace(a, b, points) for a, b in zip(times[:-1], times[1:]) if b > a]
    pts = np.concatenate(grid + [times[1:] - 1e-12])
    return float(np.max(np.abs(voltage(traj, lim, pts))))


def energy(traj: PolynomialTrajectory, lim: ArmLimits, reading: str = 'tip',
           points: int = 8) -> float:
    """Motor energy of (3.30)-(3.31) (J), integral Km V nr w dt, by Gauss-Legendre per segment.

    ``reading='motor'``: w = theta_m' (as printed, motor velocity with
    theta_m = theta_t + theta_t''/w0^2); ``reading='tip'``: w = theta_t' (the reference
    velocity; THESIS-NOTES: this one makes the max-acceleration corner optimal).
    """
    if reading not in ('motor', 'tip'):
        raise InfeasibleError('energy reading', f"must be 'motor' or 'tip', got {reading!r}")
    xg, wg = np.polynomial.legendre.leggauss(points)
    times = traj.segment_times + traj.t0
    total = 0.0
    for a, b in zip(times[:-1], times[1:]):
        if b <= a:
            continue
        tq = 0.5 * (b - a) * (xg + 1) + a
        d = traj.derivatives(tq)
        v = voltage(traj, lim, tq)
        w = d[:, 1] + d[:, 3] / lim.omega0 ** 2 if reading == 'motor' else d[:, 1]
        total += 0.5 * (b - a) * np.sum(wg * lim.km * v * lim.nr * w)
    return float(total)


def delta_max(alpha: float, theta_f: float, t_f: float, lim: ArmLimits) -> float:
    """Largest deltaM at ``alpha`` with max |V| <= Vt (section 3.3.5 procedure).

    Raises
    ------
    InfeasibleError
        If even the smallest admissible deltaM exceeds the budget.
    """
    lo, _ = delta_min(alpha, theta_f, t_f)

    def excess(d: float) -> float:
        return peak_voltage(PolynomialTrajectory(alpha, d, theta_f, t_f), lim) - lim.vt

    f_lo = excess(lo)
    if 0 < f_lo <= 1e-9 * lim.vt:      # on the corner, within round-off
        return lo
    if f_lo > 0:
        raise InfeasibleError('(3.27) command budget',
                              f'at alphaM = {alpha:g} the smallest admissible deltaM = '
                              f'{lo:.6g} already needs {f_lo + lim.vt:.4g} V > Vt = '
                              f'{lim.vt:g} V')
    hi = lo * 2
    while excess(hi) < 0:
        hi *= 2
        if hi > lo * 2 ** 40:
            return math.inf
    return brentq(excess, lo, hi, xtol=1e-9 * lo, rtol=1e-12)


@dataclass(frozen=True)
class RegionRow:
    """Feasible deltaM interval at one alphaM (JSON keys of ``trajectory feasibility``)."""

    alpha: float
    delta_min: float
    delta_max: float
    delta_min_bound: str
    delta_max_bound: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {'alpha': self.alpha, 'delta_min': self.delta_min, 'delta_max': self.delta_max,
                'delta_min_bound': self.delta_min_bound,
                'delta_max_bound': self.delta_max_bound}


def feasibility(alpha: float, theta_f: float, t_f: float, lim: ArmLimits) -> RegionRow:
    """The deltaM interval at ``alpha`` and the constraints bounding it.

    Raises
    ------
    InfeasibleError
        Bang-bang asymptote (3.23), material limit (3.25)/(3.26) or command budget (3.27).
    """
    alpha = positive(alpha, 'alpha')
    bb = 4 * abs(theta_f) / t_f ** 2
    if alpha <= bb:
        raise InfeasibleError('(3.23) bang-bang asymptote',
                              f'alphaM = {alpha:g} rad/s^2 must exceed 4 theta_f / t_f^2 = '
                              f'{bb:g} rad/s^2')
    if alpha > lim.alpha_material:
        raise InfeasibleError('(3.25)/(3.26) material limit',
                              f'alphaM = {alpha:g} rad/s^2 exceeds {lim.alpha_material:.6g} '
                              'rad/s^2')
    lo, name = delta_min(alpha, theta_f, t_f)
    hi = delta_max(alpha, theta_f, t_f, lim)
    return RegionRow(alpha, lo, hi, name, '(3.27) command budget Vt')


@dataclass(frozen=True)
class Region:
    """The feasibility region (Fig. 3.7): its boundary rows and its corners."""

    rows: list[RegionRow]
    alpha_low: float
    alpha_high: float
    theta_f: float
    t_f: float
    limits: ArmLimits

    def corner_low(self) -> tuple[float, float]:
        """(alphaM, deltaM) where the region starts (min-acceleration corner)."""
        return self.alpha_low, delta_min(self.alpha_low, self.theta_f, self.t_f)[0]

    def corner_high(self) -> tuple[float, float]:
        """(alphaM, deltaM) where it ends (max-acceleration corner)."""
        if self.alpha_high >= self.limits.alpha_material:
            return self.alpha_high, delta_max(self.alpha_high, self.theta_f, self.t_f,
                                              self.limits)
        return self.alpha_high, delta_min(self.alpha_high, self.theta_f, self.t_f)[0]


def _gap(alpha: float, theta_f: float, t_f: float, lim: ArmLimits) -> float:
    """delta_max - delta_min in log scale (negative: voltage-infeasible)."""
    lo, _ = delta_min(alpha, theta_f, t_f)
    if not math.isfinite(lo):
        return -10.0
    v = peak_voltage(PolynomialTrajectory(alpha, lo, theta_f, t_f), lim)
    return math.log(lim.vt / v)


def region(theta_f: float, t_f: float, lim: ArmLimits, n: int = 40) -> Region:
    """Compute the feasibility region: alphaM range and n boundary rows.

    Raises
    ------
    InfeasibleError
        When no alphaM satisfies every constraint (e.g. t_f too short for Vt).
    """
    theta_f = abs(as_float(theta_f, 'theta_f'))
    t_f = positive(t_f, 't_f')
    bb = 4 * theta_f / t_f ** 2
    a_max = lim.alpha_material
    if a_max <= bb:
        raise InfeasibleError('(3.25)/(3.26) material limit',
                              f'material limit {a_max:.6g} rad/s^2 is below the bang-bang '
                              f'acceleration 4 theta_f/t_f^2 = {bb:.6g} rad/s^2')
    grid = np.linspace(bb * (1 + 1e-6), a_max, 400)[1:]
    gaps = np.array([_gap(a, theta_f, t_f, lim) for a in grid])
    ok = gaps >= 0
    if not ok.any():
        best = grid[int(np.argmax(gaps))]
        v = peak_voltage(PolynomialTrajectory(best, delta_min(best, theta_f, t_f)[0],
                                              theta_f, t_f), lim)
        raise InfeasibleError('(3.27) command budget',
                              f'no alphaM in ({bb:.4g}, {a_max:.4g}] rad/s^2 keeps the command '
                              f'within Vt = {lim.vt:g} V for theta_f = {theta_f:g} rad in '
                              f't_f = {t_f:g} s (best needs {v:.4g} V): lengthen t_f or raise Vt')
    i0 = int(np.argmax(ok))
    i1 = len(ok) - 1 - int(np.argmax(ok[::-1]))
    f = (lambda a: _gap(a, theta_f, t_f, lim))
    lo = brentq(f, grid[i0 - 1], grid[i0], xtol=1e-10) if i0 > 0 else grid[0]
    hi = brentq(f, grid[i1], grid[i1 + 1], xtol=1e-10) if i1 < len(grid) - 1 else a_max
    alphas = np.linspace(lo, hi, n)
    rows = []
    for a in alphas:
        dlo, name = delta_min(a, theta_f, t_f)
        try:
            dhi = delta_max(a, theta_f, t_f, lim)
        except InfeasibleError:
            dhi = dlo
        rows.append(RegionRow(float(a), dlo, dhi, name, '(3.27) command budget Vt'))
    return Region(rows, lo, hi, theta_f, t_f, lim)


RULES = ('min-accel', 'max-accel', 'min-snap', 'centre', 'min-energy', 'min-energy-motor')


@dataclass(frozen=True)
class Design:
    """A chosen (alphaM, deltaM) with its figures (JSON keys of ``trajectory design``)."""

    alpha: float
    delta: float
    rule: str
    peak_voltage: float
    energy: float
    energy_reading: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return dict(alpha=self.alpha, delta=self.delta, rule=self.rule,
                    peak_voltage=self.peak_voltage, energy=self.energy,
                    energy_reading=self.energy_reading)


def design(theta_f: float, t_f: float, lim: ArmLimits, rule: str = 'min-energy') -> Design:
    """Pick (alphaM, deltaM) in the feasibility region by a rule of section 3.4.1.

    Rules: ``min-accel`` / ``max-accel`` (the region's corners), ``min-snap`` (lowest
    deltaM on the lower boundary), ``centre`` (area centroid of the region), ``min-energy``
    (tip-velocity reading of (3.31)) and ``min-energy-motor`` (motor-velocity reading as
    printed).  ``energy`` in the result uses the reading the rule names (tip otherwise).
    """
    if rule not in RULES:
        raise InfeasibleError('design rule', f'unknown rule {rule!r} (known: {", ".join(RULES)})')
    reg = region(theta_f, t_f, lim, n=60)
    reading = 'motor' if rule == 'min-energy-motor' else 'tip'
    if rule == 'min-accel':
        a, d = reg.corner_low()
    elif rule == 'max-accel':
        a, d = reg.corner_high()
    elif rule == 'min-snap':
        res = minimize_scalar(lambda x: delta_min(x, theta_f, t_f)[0],
                              bounds=(reg.alpha_low, reg.alpha_high), method='bounded',
                              options={'xatol': 1e-9})
        a = float(res.x)
        d = delta_min(a, theta_f, t_f)[0]
    elif rule == 'centre':
        al = np.array([r.alpha for r in reg.rows])
        lo = np.array([r.delta_min for r in reg.rows])
        hi = np.array([r.delta_max for r in reg.rows])
        w = hi - lo
        trap = np.trapezoid if hasattr(np, 'trapezoid') else np.trapz
        area = trap(w, al)
        a = float(trap(w * al, al) / area)
        d = float(trap(0.5 * (hi ** 2 - lo ** 2), al) / area)
    else:
        a, d = _min_energy(reg, reading)
    traj = PolynomialTrajectory(a, d, theta_f, t_f)
    return Design(float(a), float(d), rule, peak_voltage(traj, lim),
                  energy(traj, lim, reading), reading)


def _min_energy(reg: Region, reading: str) -> tuple[float, float]:
    """Minimise the energy over the region: a grid, then a bounded refinement."""
    best = (math.inf, 0.0, 0.0)
    th, tf, lim = reg.theta_f, reg.t_f, reg.limits
    for r in reg.rows:
        for d in np.geomspace(r.delta_min, max(r.delta_max, r.delta_min), 25):
            e = energy(PolynomialTrajectory(r.alpha, float(d), th, tf), lim, reading)
            if e < best[0]:
                best = (e, r.alpha, float(d))
    _, a0, d0 = best

    def cost(x: Array) -> float:
        a = float(np.clip(x[0], reg.alpha_low, reg.alpha_high))
        lo = delta_min(a, th, tf)[0]
        try:
            hi = delta_max(a, th, tf, lim)
        except InfeasibleError:
            return math.inf
        d = float(np.clip(x[1], lo, hi))
        return energy(PolynomialTrajectory(a, d, th, tf), lim, reading)

    from scipy.optimize import minimize
    res = minimize(cost, np.array([a0, d0]), method='Nelder-Mead',
                   options={'xatol': 1e-6, 'fatol': 1e-12, 'maxiter': 400})
    if not res.fun < best[0]:
        return a0, d0
    a = float(np.clip(res.x[0], reg.alpha_low, reg.alpha_high))
    lo = delta_min(a, th, tf)[0]
    hi = delta_max(a, th, tf, lim)
    return a, float(np.clip(res.x[1], lo, hi))


def design_move(platform: Any, payload: float, vt: float, theta_f: float, t_f: float,
                rule: str) -> tuple[str, Any, float]:
    """:func:`design` for a planner process (the trajectory server's): plain results.

    Returns ``('ok', alphaM, deltaM)``, or ``('refused', reason, 0.0)`` with the violated
    constraint when no feasible trajectory exists; ``vt`` 0 = 60 % of the command range.
    """
    try:
        lim = ArmLimits.for_platform(platform, payload, vt if vt > 0 else None)
        d = design(theta_f, t_f, lim, rule)
    except FlexarmError as exc:
        return ('refused', str(exc), 0.0)
    return ('ok', float(d.alpha), float(d.delta))


def join_move(current: Any, alpha: float, delta: float, theta_f: float, t_f: float, t0: float,
              lim: ArmLimits, points: int = 64) -> tuple[Any, str]:
    """A move of ``theta_f`` (rad) from ``current``'s end, joined to it at ``t0`` (s).

    The goal of a trajectory server that arrives during a motion: the reference in force
    plus the rest-to-rest move (3.15) of the remaining displacement started at ``t0``
    (:class:`flexarm_core.trajectory.reference.Superposition`).  The move is at rest at its
    start, so the sum keeps the reference's position, velocity, acceleration and jerk at ``t0`` and
    ends at rest at ``current.target + theta_f``.  Each part meets the limits of section
    3.3.5 alone; their sum is checked from ``t0`` on: the command (3.27) within the budget
    ``Vt`` and the acceleration within the material limit (3.25)/(3.26).

    Returns ``(reference, '')``, or ``(None, reason)`` naming the limit the sum would
    exceed (then the move can start when the current motion has ended instead).
    """
    from flexarm_core.trajectory.reference import Superposition
    if t0 >= current.end_time:                      # nothing in motion: a plain move
        return PolynomialTrajectory(alpha, delta, theta_f, t_f, current.target, t0), ''
    ref = Superposition(current, (PolynomialTrajectory(alpha, delta, theta_f, t_f, 0.0, t0),))
    cuts = sorted({t0, ref.end_time, *(b for b in ref.breakpoints if t0 < b < ref.end_time)})
    grid = [np.linspace(a, b, points) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    pts = np.concatenate(grid + [np.array(cuts[1:]) - 1e-12])
    peak_v = float(np.max(np.abs(voltage(ref, lim, pts))))
    peak_a = float(np.max(np.abs(ref.derivatives(pts)[..., 2])))
    if peak_v > lim.vt * (1 + 1e-9):
        return None, (f'joined to the motion in progress the command would reach '
                      f'{peak_v:.4g} V > the budget Vt = {lim.vt:.4g} V (3.27)')
    if peak_a > lim.alpha_material * (1 + 1e-9):
        return None, (f'joined to the motion in progress the acceleration would reach '
                      f'{peak_a:.4g} rad/s^2 > the material limit {lim.alpha_material:.4g} '
                      f'rad/s^2 (3.25)/(3.26)')
    return ref, ''
