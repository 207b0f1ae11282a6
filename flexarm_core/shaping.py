"""Input shaping: ZV, ZVD, ZVDD and EI shapers for one vibratory mode.

A shaper is a sequence of impulses (amplitudes A_i summing to 1 at times t_i, t_1 = 0)
convolved with a reference.  For a mode of natural frequency w (rad/s) and damping ratio z
the residual vibration left by the sequence, relative to a single unit impulse, is
(Singer and Seering 1990; Singhose, Seering and Singer 1994)

    V(w, z) = exp(-z w t_n) sqrt(C^2 + S^2),
    C = sum A_i exp(z w t_i) cos(w_d t_i),  S = sum A_i exp(z w t_i) sin(w_d t_i),

with w_d = w sqrt(1 - z^2) and t_n the last impulse.  With K = exp(-z pi / sqrt(1 - z^2))
and the damped half period T = pi / w_d:

* ZV: V = 0 at the design mode.  A = [1, K] / (1 + K), t = [0, T].
* ZVD: V = 0 and dV/dw = 0.  A = [1, 2K, K^2] / (1 + K)^2, t = [0, T, 2T].
* ZVDD: V, dV/dw, d2V/dw2 = 0.  A = [1, 3K, 3K^2, K^3] / (1 + K)^3, t = [0, T, 2T, 3T].
* EI (extra-insensitive): V = Vtol at the design mode with dV/dw = 0 there, so the
  vibration stays under Vtol over a wider band, and V = 0 at one frequency below and one
  above; undamped, A = [(1 + V)/4, (1 - V)/2, (1 + V)/4] at t = [0, T, 2T].  With damping
  those conditions are solved numerically (scipy.optimize.fsolve) from the published
  polynomial fits (Singhose, Seering and Singer 1994), for z <= 0.3.
* SI (specified insensitivity; Singhose, Seering and Singer 1996): V <= Vtol over a stated
  band of frequencies, f (1 -+ I/2), with the shortest duration.  Solved as linear
  programmes (scipy.optimize.linprog): impulses on a grid of a hundredth of the damped
  period, |phasor| <= Vtol imposed as its projections on 16 directions (a polygon inside the
  circle) at 61 frequencies of the band, the fewest grid steps found by bisection
  (feasibility grows with the duration).  The design is within one grid step of the
  shortest such sequence.  Of the sequences of that length, the one with the least mean
  delay sum(A_i t_i) (a second programme): without it the solver returns whichever vertex
  of the feasible set it meets first, which depends on its version and algorithm.
* Several modes: the convolution of one shaper per mode (:func:`convolve`); its vibration
  phasor is the product of the factors', so V = V_1 V_2 at every frequency (undamped;
  with damping each factor at its own design damping).

The closed-loop mode a shaper is designed for (``closed_loop_mode``, in
:mod:`flexarm_core.control.modes`: it needs the motor loop, this module only the shaper
mathematics) is the lightly damped pole pair of the scenario's linear plant under the motor
PD (3.3)-(3.4): the beam's first mode as the motor loop sees it, computed with
python-control.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.validate import in_range, non_negative_int, positive

Array = NDArray[np.float64]
KINDS = ('zv', 'zvd', 'zvdd', 'ei', 'si')
LIGHTLY_DAMPED = 0.3
"""Damping ratio under which a closed-loop pole pair is a mode of the beam (the shapers'
designs hold up to it; the motor loop's own pair is near 1)."""
SI_GRID = 100
"""Grid steps per damped period on which the SI design places its impulses."""
SI_VTOL_MIN = 1e-5
"""The smallest tolerance the SI design accepts: a hundred times the LP's feasibility
tolerance (HiGHS, 1e-7), under which even V <= 1e-12 over a band of 1.5 came out met."""


@dataclass(frozen=True)
class Shaper:
    """An impulse sequence designed for one mode.

    Attributes
    ----------
    kind : str
        ``'zv'``, ``'zvd'``, ``'zvdd'`` or ``'ei'``.
    amplitudes : ndarray, shape (n,)
        A_i (-), summing to 1.
    times : ndarray, shape (n,)
        t_i (s), increasing, t_1 = 0.
    frequency : float
        Design natural frequency (Hz).
    damping : float
        Design damping ratio (-).
    vtol : float
        Tolerated vibration of the EI and SI shapers (-), 0 for the others.
    band : float
        SI: the relative width I of the band f (1 -+ I/2) where V <= vtol (-); 0 else.
    modes : tuple of (float, float)
        A convolved shaper's further modes (Hz, damping ratio) after the first.
    """

    kind: str
    amplitudes: Array
    times: Array
    frequency: float
    damping: float
    vtol: float = 0.0
    band: float = 0.0
    modes: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        a = np.asarray(self.amplitudes, dtype=float)
        t = np.asarray(self.times, dtype=float)
        if a.shape != t.shape or a.ndim != 1 or not len(a):
            raise ConfigError(f'amplitudes {a.shape} and times {t.shape} must be equal 1-D',
                              key='shaper')
        if not np.all(np.isfinite(a)) or abs(a.sum() - 1.0) > 1e-9:
            raise ConfigError('amplitudes must be finite and sum to 1, sum '
                              f'{float(a.sum()):.12g}', key='shaper.amplitudes')
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ConfigError('times must start at 0 and increase', key='shaper.times')
        object.__setattr__(self, 'amplitudes', a)
        object.__setattr__(self, 'times', t)

    @property
    def duration(self) -> float:
        """Time of the last impulse (s): the delay the shaper adds to a move."""
        return float(self.times[-1])

    def residual(self, frequency: ArrayLike, damping: float | None = None) -> Array:
        """Residual vibration V (-) of modes at ``frequency`` (Hz), any shape.

        ``damping`` defaults to the design damping.
        """
        z = self.damping if damping is None else float(damping)
        return residual_vibration(self.amplitudes, self.times, frequency, z)

    def insensitivity(self, level: float = 0.05, span: float = 0.6, points: int = 6001
                      ) -> float:
        """Width of the frequency band around the design (relative) where V <= level (-)."""
        r = np.linspace(1 - span, 1 + span, points)
        ok = self.residual(r * self.frequency) <= level + 1e-12
        i0 = points // 2
        if not ok[i0]:
            return 0.0
        lo = i0
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        hi = i0
        while hi < points - 1 and ok[hi + 1]:
            hi += 1
        return float(r[hi] - r[lo])

    def shape(self, signal: ArrayLike, dt: float) -> Array:
        """The shaped signal sum A_i u(t - t_i) of samples ``signal`` (time on axis 0).

        Delays are rounded to whole samples of ``dt`` (s); before t = 0 the signal is held
        at its first value.
        """
        u = np.asarray(signal, dtype=float)
        out = np.zeros_like(u)
        for a, t in zip(self.amplitudes, self.times):
            k = int(round(t / dt))
            if k == 0:
                out += a * u
            else:
                shifted = np.concatenate([np.repeat(u[:1], min(k, len(u)), axis=0), u[:-k]])
                out += a * shifted[:len(u)]
        return out

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (amplitudes, times in s, the design mode)."""
        out = {'type': self.kind, 'amplitudes': self.amplitudes.tolist(),
               'times': self.times.tolist(), 'frequency': self.frequency,
               'damping': self.damping, 'vtol': self.vtol, 'duration': self.duration}
        if self.band:
            out['band'] = self.band
        if self.modes:
            out['modes'] = [list(m) for m in ((self.frequency, self.damping), *self.modes)]
        return out


def residual_vibration(amplitudes: ArrayLike, times: ArrayLike, frequency: ArrayLike,
                       damping: float) -> Array:
    """V(w, z) of an impulse sequence, relative to one unit impulse (module docstring).

    Parameters
    ----------
    amplitudes, times : array_like, shape (n,)
        The sequence (-, s).
    frequency : array_like, shape (...)
        Natural frequencies of the modes (Hz).
    damping : float
        Damping ratio of the modes, in [0, 1).

    Returns
    -------
    ndarray, shape (...)
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    w = 2 * np.pi * np.asarray(frequency, dtype=float)[..., None]
    wd = w * math.sqrt(1 - damping ** 2)
    e = np.exp(damping * w * (t - t[-1]))
    c = np.sum(a * e * np.cos(wd * t), axis=-1)
    s = np.sum(a * e * np.sin(wd * t), axis=-1)
    return np.hypot(c, s)


def design_shaper(kind: str, frequency: float, damping: float = 0.0, vtol: float = 0.05,
                  insensitivity: float = 0.4) -> Shaper:
    """Design a shaper for a mode of ``frequency`` (Hz) and ``damping`` ratio (-).

    Parameters
    ----------
    kind : str
        ``'zv'``, ``'zvd'``, ``'zvdd'``, ``'ei'`` or ``'si'``.
    vtol : float
        Tolerated residual vibration of the EI and SI shapers (-), in (0, 0.5).
    insensitivity : float
        SI: the relative band width I, V <= vtol over f (1 -+ I/2), in (0, 1.5].

    Raises
    ------
    ConfigError
        Naming the field and its bound.
    """
    if kind not in KINDS:
        raise ConfigError(f'must be one of {", ".join(KINDS)}, got {kind!r}', key='type')
    f = positive(frequency, 'frequency')
    z = in_range(damping, 'damping', 0.0, 1.0, open_hi=True)
    half = 1.0 / (2 * f * math.sqrt(1 - z * z))          # T = pi / w_d
    k = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    if kind not in ('ei', 'si'):
        n = {'zv': 1, 'zvd': 2, 'zvdd': 3}[kind]
        amps = np.array([math.comb(n, i) * k ** i for i in range(n + 1)]) / (1 + k) ** n
        return Shaper(kind, amps, half * np.arange(n + 1), f, z)
    v = in_range(vtol, 'vtol', 0.0, 0.5, open_lo=True, open_hi=True)
    if kind == 'si':
        return design_si(f, z, v, insensitivity)
    return _ei(f, z, v)


def design_si(frequency: float, damping: float = 0.0, vtol: float = 0.05,
              insensitivity: float = 0.4, grid: int = SI_GRID, angles: int = 16,
              points: int = 61, method: str = 'highs') -> Shaper:
    """The specified-insensitivity shaper: V <= ``vtol`` over f (1 -+ I/2), shortest.

    Parameters
    ----------
    frequency : float
        Design (centre) frequency f (Hz).
    damping : float
        Damping ratio of the mode (-), in [0, 1).
    vtol : float
        Tolerated vibration (-), in [:data:`SI_VTOL_MIN`, 0.5).
    insensitivity : float
        Relative band width I (-), in (0, 1.5].
    grid, angles, points : int
        Impulse grid steps per damped period (>= 2), directions of the polygon that bounds
        the phasor (>= 3), frequencies of the band the bound is imposed at (>= 2) (module
        docstring).
    method : str
        scipy's ``linprog`` method ('highs', 'highs-ds', 'highs-ipm'): the least-mean-delay
        programme has one optimum, so each gives the same shaper.

    Raises
    ------
    ConfigError
        Naming the bound (``insensitivity``) when no sequence of up to 20 periods holds it.
    """
    from scipy.optimize import linprog
    f = positive(frequency, 'frequency')
    z = in_range(damping, 'damping', 0.0, 1.0, open_hi=True)
    # under SI_VTOL_MIN the bound is beneath the LP's feasibility tolerance (HiGHS' 1e-7):
    # any band would pass
    v = in_range(vtol, 'vtol', SI_VTOL_MIN, 0.5, open_hi=True)
    width = in_range(insensitivity, 'insensitivity', 0.0, 1.5, open_lo=True)
    # a grid of one step a period puts every impulse in phase at the design frequency (V = 1
    # whatever the length); fewer than 3 directions do not bound the phasor; one point is no
    # band
    grid = non_negative_int(grid, 'grid', low=2)
    angles = non_negative_int(angles, 'angles', low=3)
    points = non_negative_int(points, 'points', low=2)
    sq = math.sqrt(1 - z * z)
    h = 1.0 / (f * sq * grid)                              # s, the grid step
    w = 2 * np.pi * f * np.linspace(1 - width / 2, 1 + width / 2, points)[:, None]
    phi = 2 * np.pi * np.arange(angles) / angles
    bound = v * math.cos(math.pi / angles)                # the polygon inside |P| <= v

    def solve(n: int, cost: Array | None = None) -> Array | None:
        t = h * np.arange(n + 1)
        e = np.exp(z * w * (t - t[-1]))
        c, s_ = e * np.cos(w * sq * t), e * np.sin(w * sq * t)       # (points, n + 1)
        rows = (c[:, None, :] * np.cos(phi)[None, :, None]
                + s_[:, None, :] * np.sin(phi)[None, :, None]).reshape(-1, n + 1)
        res = linprog(np.zeros(n + 1) if cost is None else cost, A_ub=rows,
                      b_ub=np.full(len(rows), bound), A_eq=np.ones((1, n + 1)), b_eq=[1.0],
                      bounds=(0, None), method=method)
        return res.x if res.status == 0 else None

    hi, found = grid // 2, None                          # the ZV's half period first
    while hi <= 20 * grid:
        found = solve(hi)
        if found is not None:
            break
        hi *= 2
    if found is None:
        raise ConfigError(f'no shaper of up to 20 periods holds V <= {v:g} over a band of '
                          f'{width:g}', key='insensitivity')
    lo = 0                                               # infeasible (one impulse: V = 1)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        x = solve(mid)
        if x is None:
            lo = mid
        else:
            hi, found = mid, x
    # among the sequences of the shortest length, the least mean delay (in grid steps)
    found = solve(hi, np.arange(hi + 1, dtype=float))
    if found is None:                                    # pragma: no cover (feasible above)
        raise ConfigError('the least-delay programme failed at a feasible length',
                          key='insensitivity')
    keep = found > 1e-9
    keep[0] = True                                      # the sequence starts at t = 0
    amps = found[keep]
    times = (h * np.arange(hi + 1))[keep]
    return Shaper('si', amps / amps.sum(), times, f, z, v, width)


def convolve(*shapers: Shaper) -> Shaper:
    """One shaper for several modes: the convolution of ``shapers`` (one per mode).

    Impulses at t_i + s_j with amplitudes A_i B_j (coincident times merged); the phasor of
    the result is the product of the factors' (module docstring).  ``kind`` joins the
    factors' kinds with '*'; ``frequency``/``damping`` are the first factor's, ``modes``
    the others'.
    """
    if not shapers:
        raise ConfigError('needs at least one shaper', key='shaper')
    amps, times = shapers[0].amplitudes, shapers[0].times
    for sh in shapers[1:]:
        t = (times[:, None] + sh.times[None, :]).ravel()
        a = (amps[:, None] * sh.amplitudes[None, :]).ravel()
        key = np.round(t, 12)
        uniq, inv = np.unique(key, return_inverse=True)
        times = np.array([t[inv == i][0] for i in range(len(uniq))])
        amps = np.bincount(inv.ravel(), weights=a)
    first = shapers[0]
    modes = tuple((sh.frequency, sh.damping) for sh in shapers[1:])
    return Shaper('*'.join(sh.kind for sh in shapers), amps, times, first.frequency,
                  first.damping, first.vtol, first.band, modes)


EI_STEPS = 40
"""Damping steps from 0 along which the EI solution is followed when Singhose's fits do not
start the solver close enough (:func:`design_shaper`)."""


def ei_fit(z: float, v: float) -> tuple[Array, float]:
    """Singhose's published polynomial fits of the damped EI shaper (z <= 0.3).

    Returns the amplitudes, shape (3,), and the middle impulse time as a fraction of the
    damped period; the last impulse is at one damped period.  Used as the starting point of
    the exact design and as its cross-check (the fits hold V within a few % of Vtol).
    """
    a1 = 0.24968 + 0.24961 * v + (0.80008 + 1.23328 * v) * z + (0.49599 + 3.17316 * v) * z * z
    a3 = 0.25149 + 0.21474 * v + (-0.83249 + 1.41498 * v) * z + (0.85181 - 4.90094 * v) * z * z
    t2 = (0.4999 + (0.46159 + 8.57843 * v) * v * z + (4.26169 - 108.644 * v) * v * z * z
          + (1.75601 + 336.989 * v) * v * z ** 3)
    return np.array([a1, 1 - a1 - a3, a3]), t2


def _ei(f: float, z: float, v: float) -> Shaper:
    # The exact conditions: V = Vtol with dV/dw = 0 at the design mode, and V = 0 (both parts
    # of the vibration phasor) at one lower and one higher frequency, the two unknowns
    # r_lo, r_hi (relative).  Undamped the solution is the closed form; with damping it is
    # solved from Singhose's fits (scipy.optimize.fsolve), or where they start it outside its
    # basin, followed in damping from the closed form.
    from scipy.optimize import fsolve
    if z > 0.3:
        raise ConfigError(f'the EI design holds for damping <= 0.3, got {z:g}', key='damping')
    # solved for a 1 Hz mode (times in periods of the mode), then scaled: the conditions are
    # invariant under w -> k w, t -> t / k
    w = 2 * np.pi

    def equations(zz: float) -> Any:
        sq = math.sqrt(1 - zz * zz)

        def phasor(x: Array, r: float) -> tuple[complex, complex]:
            """The vibration phasor at r = w/w_design and its derivative in r."""
            a1, a2, t2, t3 = x[:4]
            amps = np.array([a1, a2, 1 - a1 - a2])
            times = np.array([0.0, t2, t3])
            k = zz * w * (times - t3) + 1j * w * sq * times
            terms = amps * np.exp(k * r)
            return complex(np.sum(terms)), complex(np.sum(terms * k))

        def eqs(x: Array) -> list[float]:
            p, dp = phasor(x, 1.0)
            lo, hi = phasor(x, x[4])[0], phasor(x, x[5])[0]
            # |P| = Vtol and d|P|/dr = Re(conj(P) dP/dr)/|P| = 0
            return [abs(p) - v, (p.conjugate() * dp).real, lo.real, lo.imag, hi.real, hi.imag]
        return eqs

    def solve(zz: float, x0: Array) -> tuple[Array | None, str]:
        eqs = equations(zz)
        # a root is a root whatever fsolve's progress flag says (over 16 000 solves of a
        # (damping, vtol) grid it said 'not making good progress' once, at a residual of 8e-17)
        x, _info, _ok, msg = fsolve(eqs, x0, full_output=True, xtol=1e-13)
        return (x if max(abs(np.array(eqs(x)))) <= 1e-9 else None), msg

    amps, t2 = ei_fit(z, v)
    sq = math.sqrt(1 - z * z)
    r0 = math.acos(-(1 - v) / (1 + v)) / math.pi          # the undamped zeros: r0, 2 - r0
    x, _ = solve(z, np.array([amps[0], amps[1], t2 / sq, 1 / sq, r0, 2 - r0]))
    if x is None:
        # the fits' start is outside the solution's basin (small or large vtol): follow the
        # solution from the undamped closed form, each damping step started from the last
        x = np.array([(1 + v) / 4, (1 - v) / 2, 0.5, 1.0, r0, 2 - r0])
        for zz in np.linspace(0.0, z, EI_STEPS + 1)[1:]:
            x, why = solve(float(zz), x)
            if x is None:
                raise ConfigError(f'no EI shaper for damping {z:g}, vtol {v:g}: followed from '
                                  'the undamped closed form, the solution ends near damping '
                                  f"{zz:.3g} (scipy fsolve: {' '.join(why.split())})",
                                  key='damping')
    a1, a2, t2s, t3 = x[:4]
    return Shaper('ei', np.array([a1, a2, 1 - a1 - a2]), np.array([0.0, t2s, t3]) / f, f, z,
                  v)


__all__ = ['KINDS', 'LIGHTLY_DAMPED', 'SI_GRID', 'Shaper', 'convolve', 'design_shaper',
           'design_si', 'ei_fit', 'residual_vibration']
