"""Online payload estimation, chapter 5, and the tip estimate (2.68).

General estimator (5.4)-(5.5): with the beam written as (5.1),
theta_t = g11 theta_m + g12 F_t, G_coup = g21 theta_m + g22 F_t, and the inertial tip force
F_t = -m l s^2 theta_t (5.2),

    m = N(s) / D(s),   N = g21 theta_m - G_coup,
                       D = l s^2 ((g11 g22 - g12 g21) theta_m + g12 G_coup)       (5.5)

(after clearing the common denominators).  Forms provided:

* single mass (5.30): N = G_coup, D = l^2 s^2 (theta_m - G_coup / c);
* two masses (5.33), interior mass m1 at l/2 (massless tip), w^2 = E I/(2 m1 l^3): re-derived
  (sympy) as N = (s^2 + 48 w^2) G_coup - (6 E I / l) s^2 theta_m,
  D = l^2 s^2 ((s^2 + 96 w^2)/2 theta_m - l (7 s^2 + 1536 w^2)/(96 E I) G_coup),
  which tends to (5.30) as m1 -> 0.  (The printed (5.31)-(5.33) are garbled in the dump.)

Filtering (5.34)-(5.37): N and D are multiplied by F(s) = (wf/(s + wf))^r (r = the highest
power of s, 2 for (5.30)), discretised as F(z) = ((1 - e^{-wf T}) z/(z - e^{-wf T}))^r and
s -> (1 - z^-1)/T (5.37).  THESIS-NOTES: the gain of (5.41) is (1 - e^{-wf T})^2 = 3.92e-4 at
wf = 10 rad/s, T = 2 ms, and (5.37) has (z - 1)^2 in its numerator.  The backward differences
of order j lag by j/2 samples; every term is delayed to the lag of the highest order, so N
and D describe the same instant (THESIS-NOTES: without it the estimate is biased by +2..+7 %).

Acceptance (section 5.5.1): running mean and standard deviation of the last ``window``
estimates, accept when std < sigma_m (``rule='printed'``; initial mean and std -2 kg).  Under
gauge noise the printed rule rarely accepts heavy payloads (THESIS-NOTES), so the default
``rule='relative'`` accepts when std < rel_tol x |mean|.  Samples whose |D| is below
``den_fraction`` x the largest |D| seen (zero crossings of the tip acceleration) or that are
not finite are skipped and counted.  Beam-mass correction: m = m_e - m_b/4.

Missing samples (a node that fell behind its keep-last input, a stalled machine): the
filter and the differences of (5.37) assume one sample per ``dt``, so with ``t`` given a gap
is bridged by linear interpolation of the raw signals (the samples never read are fed as
interpolated ones).  Measured on the adaptive carbon scenario's record (gaps mid-move at 16
positions): bridged, 10, 20 and 30 missing samples moved its first estimate by 1.1, 1.4 and
0.9 % at most, below the estimator's own 2 % on that record (skipped, 10 moved it by up to
11 %); 50 missing moved it by 4.6 %, 100 by 7.8 %.  So up to ``max_bridge`` (30) missing
the estimates are kept; after a longer gap they are withheld from the window (counted
``skipped['gap']``) until the filter has forgotten the interpolated span
(:attr:`PayloadEstimator.settle`): no estimate rather than a wrong one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.validate import non_negative, non_negative_int, positive

Array = NDArray[np.float64]

MAX_BRIDGE = 30
"""Missing samples bridged with the estimates kept (see the module docstring)."""
SETTLE_TAIL = 1e-3
"""Share of the filter's memory left when estimates are taken again after a long gap."""


def tip_estimate(theta_m: ArrayLike, g_coup: ArrayLike, stiffness: float) -> Array:
    """theta_te = theta_m - G_coup / c (2.68), rad."""
    return np.asarray(theta_m, dtype=float) - np.asarray(g_coup, dtype=float) / positive(
        stiffness, 'stiffness')


@dataclass(frozen=True)
class EstimatorModel:
    """N = sum_j (a_m[j] theta_m + a_g[j] G) s^j and D likewise (ascending powers of s)."""

    name: str
    a_m: tuple[float, ...]
    a_g: tuple[float, ...]
    b_m: tuple[float, ...]
    b_g: tuple[float, ...]

    @property
    def order(self) -> int:
        """Highest power of s in N or D."""
        return max(len(self.a_m), len(self.a_g), len(self.b_m), len(self.b_g)) - 1

    @classmethod
    def single_mass(cls, length: float, stiffness: float) -> 'EstimatorModel':
        """(5.30): m = G / (l^2 s^2 (theta_m - G/c))."""
        l2 = positive(length, 'length') ** 2
        c = positive(stiffness, 'stiffness')
        return cls('single_mass', (0.0,), (1.0,), (0.0, 0.0, l2), (0.0, 0.0, -l2 / c))

    @classmethod
    def two_mass(cls, ei: float, length: float, m1: float) -> 'EstimatorModel':
        """(5.33) re-derived, interior mass m1 (kg) at l/2, see the module docstring."""
        ell = positive(length, 'length')
        ei = positive(ei, 'ei')
        w2 = ei / (2 * positive(m1, 'm1') * ell ** 3)
        l2 = ell ** 2
        a_m = (0.0, 0.0, -6 * ei / ell)
        a_g = (48 * w2, 0.0, 1.0)
        b_m = (0.0, 0.0, l2 * 96 * w2 / 2, 0.0, l2 / 2)
        k = l2 * ell / (96 * ei)
        b_g = (0.0, 0.0, -k * 1536 * w2, 0.0, -k * 7)
        return cls('two_mass', a_m, a_g, b_m, b_g)


@dataclass(frozen=True)
class EstimatorConfig:
    """Estimator settings (SI).

    Attributes
    ----------
    dt : float
        Sample time (s).
    wf : float or None
        Filter cut-off (rad/s); None = no filter.
    window : int
        Estimates in the running window (j).
    sigma_m : float
        Printed acceptance threshold on the std (kg).
    rule : str
        ``'relative'`` (default) or ``'printed'``.
    rel_tol : float
        Relative threshold of the relative rule (-).
    den_fraction : float
        Skip samples with |D| below this fraction of the largest |D| seen (-).
    beam_mass : float
        Subtract beam_mass / 4 from accepted estimates (kg) (5.5.1); 0 = off.
    initial : float
        Mean and std reported before the window is full (kg), -2 as in the thesis.
    max_bridge : int
        Missing samples (a gap in ``t``) bridged by interpolation with the estimates kept;
        after a longer gap they are withheld for :attr:`PayloadEstimator.settle` samples.
    """

    dt: float
    wf: float | None = None
    window: int = 100
    sigma_m: float = 1e-3
    rule: str = 'relative'
    rel_tol: float = 0.15
    den_fraction: float = 0.1
    beam_mass: float = 0.0
    initial: float = -2.0
    max_bridge: int = MAX_BRIDGE

    def __post_init__(self) -> None:
        positive(self.dt, 'estimator.dt')
        if self.wf is not None:
            positive(self.wf, 'estimator.wf')
        if isinstance(self.window, bool) or int(self.window) != self.window or self.window < 2:
            raise ConfigError(f'must be an integer >= 2, got {self.window!r}',
                              key='estimator.window')
        positive(self.sigma_m, 'estimator.sigma_m')
        positive(self.rel_tol, 'estimator.rel_tol')
        if self.rule not in ('relative', 'printed'):
            raise ConfigError(f"must be 'relative' or 'printed', got {self.rule!r}",
                              key='estimator.rule')
        if not 0.0 <= self.den_fraction < 1.0:
            raise ConfigError(f'must be in [0, 1), got {self.den_fraction!r}',
                              key='estimator.den_fraction')
        non_negative(self.beam_mass, 'estimator.beam_mass')
        non_negative_int(self.max_bridge, 'estimator.max_bridge')


def default_wf(omega_max: float) -> float:
    """Half a decade above the highest natural frequency: wf = sqrt(10) w_max (rad/s)."""
    return math.sqrt(10.0) * positive(omega_max, 'omega_max')


@dataclass
class EstimatorState:
    """What :meth:`PayloadEstimator.update` returns (arrays of shape (B,)).

    ``estimate`` is the raw m_k (nan when the sample was skipped); ``mean``/``std`` the window
    statistics; ``accepted`` latches True; ``payload`` the accepted value (corrected), nan
    until accepted; ``time_accepted`` (s) nan until accepted; ``skipped`` counts by reason.
    """

    estimate: Array
    mean: Array
    std: Array
    accepted: NDArray[np.bool_]
    payload: Array
    time_accepted: Array
    skipped: dict[str, Array] = field(default_factory=dict)


class PayloadEstimator:
    """Streaming estimator: ``update(theta_m, g_coup, t) -> EstimatorState`` per sample.

    Attributes
    ----------
    settle : int
        Samples after a gap longer than ``config.max_bridge`` whose estimates are withheld
        (as are the interpolated ones of the gap itself): the interpolated span's
        error decays through the filter cascade of (5.36), r first-order stages of time
        constant 1/wf (r = 2 for (5.30)), whose impulse response keeps
        Q(r, x) = e^-x sum_{i<r} x^i / i! of its area beyond x = wf t; withheld until
        Q < :data:`SETTLE_TAIL` (x = 9.23 for r = 2: 462 samples at wf = 10 rad/s,
        T = 2 ms), plus the differences' history.  Without a filter: the history alone.
    bridged : int
        Samples fed by interpolation so far.
    long_gaps : int
        Gaps longer than ``config.max_bridge`` so far.
    """

    def __init__(self, model: EstimatorModel, config: EstimatorConfig, batch: int = 1) -> None:
        self.model = model
        self.config = config
        self.reset(batch)

    def reset(self, batch: int | None = None) -> None:
        """Forget everything (e.g. after a payload change)."""
        if batch is not None:
            self.batch = int(batch)
        b = self.batch
        cfg = self.config
        self._k = 0
        self._order = self.model.order
        self._r = max(self._order, 1)
        self._e = math.exp(-cfg.wf * cfg.dt) if cfg.wf is not None else 0.0
        self._filt = None                 # (r, 2, B) cascade states for theta_m, G
        self._hist = np.zeros((self._order + self._order // 2 + 1, 2, b))
        self._w_num = self._weights(self.model.a_m, self.model.a_g)
        self._w_den = self._weights(self.model.b_m, self.model.b_g)
        self._n_hist = 0
        if cfg.wf is None:
            self.settle = self._hist.shape[0]
        else:                             # Q(r, x) = tail: scipy's inverse of gammaincc
            from scipy.special import gammainccinv
            x = float(gammainccinv(self._r, SETTLE_TAIL))
            self.settle = self._hist.shape[0] + math.ceil(x / (cfg.wf * cfg.dt))
        self.bridged = self.long_gaps = 0
        self._hold = 0                    # samples whose estimates are still withheld
        self._t_last: float | None = None
        self._raw: tuple[Array, Array] | None = None      # last raw inputs (held if bad)
        self._dmax = np.zeros(b)
        self._win = np.full((cfg.window, b), np.nan)
        self._n_win = np.zeros(b, dtype=int)
        self._pos = np.zeros(b, dtype=int)
        self._accepted = np.zeros(b, dtype=bool)
        self._payload = np.full(b, np.nan)
        self._t_acc = np.full(b, np.nan)
        self._skipped = {'non_finite': np.zeros(b, dtype=int),
                         'small_denominator': np.zeros(b, dtype=int),
                         'warm_up': np.zeros(b, dtype=int),
                         'gap': np.zeros(b, dtype=int)}
        # batch 1 (a ROS node, one simulated run): the same arithmetic on Python floats
        self._one = b == 1
        if self._one:
            self._f1: list[list[float]] | None = None
            self._h1 = [(0.0, 0.0)] * self._hist.shape[0]
            self._d1 = 0.0
            self._w1 = np.full(cfg.window, np.nan)
            self._nw1 = self._p1 = 0
            self._acc1 = False
            self._m1 = self._t1 = math.nan
            self._sk1 = {'non_finite': 0, 'small_denominator': 0, 'warm_up': 0, 'gap': 0}

    def _filter(self, x: Array) -> Array:
        if self.config.wf is None:
            return x
        e = self._e
        if self._filt is None:
            self._filt = np.repeat(x[None], self._r, axis=0)
        y = x
        for i in range(self._r):
            self._filt[i] = e * self._filt[i] + (1 - e) * y
            y = self._filt[i]
        return y

    def _weights(self, coeffs_m: tuple[float, ...], coeffs_g: tuple[float, ...]
                 ) -> list[tuple[int, float, float]]:
        """(history index, weight on theta_m, weight on G) of sum_j coef_j D^j x.

        D^j is the j-th backward difference / dt^j, delayed by (jmax - j)//2 samples to the
        lag of the highest order (centred differences of (5.30)/(5.33), THESIS-NOTES).
        """
        jmax = self._order
        dt = self.config.dt
        acc: dict[int, list[float]] = {}
        for j in range(jmax + 1):
            cm = coeffs_m[j] if j < len(coeffs_m) else 0.0
            cg = coeffs_g[j] if j < len(coeffs_g) else 0.0
            if cm == 0.0 and cg == 0.0:
                continue
            delay = (jmax - j) // 2
            for i in range(j + 1):
                w = (-1) ** i * math.comb(j, i) / dt ** j
                a = acc.setdefault(delay + i, [0.0, 0.0])
                a[0] += cm * w
                a[1] += cg * w
        return [(i, wm, wg) for i, (wm, wg) in sorted(acc.items())]

    def _combine(self, weights: list[tuple[int, float, float]]) -> Array:
        """The weighted sum of the filtered history (see :meth:`_weights`)."""
        hist = self._hist          # hist[i] = filtered (theta_m, G) i samples ago
        out = np.zeros(self.batch)
        for i, wm, wg in weights:
            if wm:
                out += wm * hist[i, 0]
            if wg:
                out += wg * hist[i, 1]
        return out

    def update(self, theta_m: ArrayLike, g_coup: ArrayLike, t: float | None = None
               ) -> EstimatorState:
        """Process one sample.

        Parameters
        ----------
        theta_m, g_coup : array_like, shape (B,) or scalar
            Motor angle (rad) and coupling torque (N m).
        t : float, optional
            Time of the sample (s).  Given, a step of more than one ``dt`` since the last
            sample is a gap: the missing samples are fed first, interpolated linearly
            (:attr:`bridged`); past ``config.max_bridge`` missing, the estimates are withheld
            for :attr:`settle` samples (``skipped['gap']``).  A time at or before the last
            is taken as the next sample.

        Returns
        -------
        EstimatorState
            The state after this sample.
        """
        if self._one:
            th: Any = float(np.asarray(theta_m, dtype=float).reshape(-1)[0])
            g: Any = float(np.asarray(g_coup, dtype=float).reshape(-1)[0])
            fin = math.isfinite
        else:
            th = np.broadcast_to(np.asarray(theta_m, dtype=float), (self.batch,))
            g = np.broadcast_to(np.asarray(g_coup, dtype=float), (self.batch,))
            fin = np.isfinite
        # the raw inputs with a non-finite value held at the last finite one: a gap's far end
        last = self._raw if self._raw is not None else (0.0, 0.0)
        if self._one:
            held = (th if fin(th) else last[0], g if fin(g) else last[1])
        else:
            held = (np.where(fin(th), th, last[0]), np.where(fin(g), g, last[1]))
        if t is not None:
            t = float(t)
            if self._t_last is not None:
                n = int(round((t - self._t_last) / self.config.dt))
                if n > 1:
                    self._bridge(n - 1, *held)
            self._t_last = t
        self._raw = held
        return self._step(th, g, t)

    def _bridge(self, missing: int, th1: Any, g1: Any) -> None:
        """Feed ``missing`` samples interpolated from the last raw inputs to ``th1``, ``g1``."""
        if missing > self.config.max_bridge:
            self.long_gaps += 1
            self._hold = max(self._hold, missing + self.settle)
        th0, g0 = self._raw
        dt = self.config.dt
        for j in range(1, missing + 1):
            f = j / (missing + 1)
            self._step(th0 + f * (th1 - th0), g0 + f * (g1 - g0), self._t_last + j * dt)
        self.bridged += missing

    def _step(self, th: Any, g: Any, t: float | None) -> EstimatorState:
        """One sample of (5.36)-(5.37) and the window (floats for a batch of one)."""
        hold = self._hold > 0
        if hold:
            self._hold -= 1
        if self._one:
            return self._update_one(th, g, t, hold)
        cfg = self.config
        time = self._k * cfg.dt if t is None else float(t)
        self._k += 1
        finite = np.isfinite(th) & np.isfinite(g)
        self._skipped['non_finite'] += ~finite
        if self._n_hist:
            prev = self._hist[0]
            th = np.where(finite, th, prev[0] if cfg.wf is None else self._filt[-1, 0])
            g = np.where(finite, g, prev[1] if cfg.wf is None else self._filt[-1, 1])
        else:
            th = np.where(finite, th, 0.0)
            g = np.where(finite, g, 0.0)
        xf = self._filter(np.stack([th, g]))
        self._hist[1:] = self._hist[:-1]          # shift the history by one sample
        self._hist[0] = xf
        self._n_hist += 1
        est = np.full(self.batch, np.nan)
        if self._n_hist >= self._hist.shape[0]:
            num = self._combine(self._w_num)
            den = self._combine(self._w_den)
            if hold:
                # the interpolated span's denominators are not the arm's: neither an estimate
                # nor the largest |D| (a kink at the gap's ends would skip every later one)
                self._skipped['gap'] += finite
                ok = np.zeros_like(finite)
            else:
                self._dmax = np.maximum(self._dmax, np.abs(den))
                ok = finite & (np.abs(den) > cfg.den_fraction * self._dmax) & (self._dmax > 0)
                self._skipped['small_denominator'] += finite & ~ok
            with np.errstate(divide='ignore', invalid='ignore'):
                est = np.where(ok, num / np.where(ok, den, 1.0), np.nan)
            rows = np.nonzero(ok)[0]
            self._win[self._pos[rows], rows] = est[rows]
            self._pos[rows] = (self._pos[rows] + 1) % cfg.window
            self._n_win[rows] = np.minimum(self._n_win[rows] + 1, cfg.window)
        else:
            self._skipped['warm_up'] += 1
        return self._state(est, time)

    def _update_one(self, th: float, g: float, t: float | None, hold: bool = False
                    ) -> EstimatorState:
        """:meth:`_step` for a batch of one, on floats (5x faster; same results to 1e-12)."""
        cfg = self.config
        time = self._k * cfg.dt if t is None else float(t)
        self._k += 1
        sk = self._sk1
        finite = math.isfinite(th) and math.isfinite(g)
        if not finite:                   # the sample is held (both signals), as batched
            sk['non_finite'] += 1
            if self._n_hist:
                th, g = self._h1[0] if cfg.wf is None else self._f1[-1]
            else:
                th = g = 0.0
        if cfg.wf is not None:                       # the cascade of (5.36)-(5.37)
            e = self._e
            if self._f1 is None:
                self._f1 = [[th, g] for _ in range(self._r)]
            y0, y1 = th, g
            for st in self._f1:
                st[0] = e * st[0] + (1 - e) * y0
                st[1] = e * st[1] + (1 - e) * y1
                y0, y1 = st
            th, g = y0, y1
        self._h1 = [(th, g)] + self._h1[:-1]
        self._n_hist += 1
        est = math.nan
        if self._n_hist >= len(self._h1):
            num = _combine_one(self._w_num, self._h1)
            den = _combine_one(self._w_den, self._h1)
            if hold:                          # as batched: neither estimate nor |D|max
                ok = False
                sk['gap'] += finite
            else:
                self._d1 = max(self._d1, abs(den))
                ok = finite and abs(den) > cfg.den_fraction * self._d1 and self._d1 > 0
            if ok:
                est = num / den
                self._w1[self._p1] = est
                self._p1 = (self._p1 + 1) % cfg.window
                self._nw1 = min(self._nw1 + 1, cfg.window)
            elif finite and not hold:
                sk['small_denominator'] += 1
        else:
            sk['warm_up'] += 1
        mean = std = cfg.initial
        if self._nw1 >= cfg.window:
            mean, std = _mean_std(self._w1)
            good = (std < cfg.sigma_m if cfg.rule == 'printed'
                    else std < cfg.rel_tol * abs(mean))
            corrected = mean - cfg.beam_mass / 4.0
            if good and corrected > 0 and not self._acc1:
                self._acc1, self._m1, self._t1 = True, corrected, time
        return EstimatorState(
            estimate=np.array([est]), mean=np.array([mean]), std=np.array([std]),
            accepted=np.array([self._acc1]), payload=np.array([self._m1]),
            time_accepted=np.array([self._t1]),
            skipped={k: np.array([v]) for k, v in sk.items()})

    def _state(self, est: Array, time: float) -> EstimatorState:
        cfg = self.config
        full = self._n_win >= cfg.window
        if np.any(full):
            with np.errstate(invalid='ignore'):
                mean = np.where(full, np.mean(self._win, axis=0), cfg.initial)
                std = np.where(full, np.std(self._win, axis=0), cfg.initial)
        else:
            mean = np.full(self.batch, cfg.initial)
            std = np.full(self.batch, cfg.initial)
        if cfg.rule == 'printed':
            ok = full & (std < cfg.sigma_m)
        else:
            ok = full & (std < cfg.rel_tol * np.abs(mean))
        corrected = mean - cfg.beam_mass / 4.0
        ok = ok & (corrected > 0) & ~self._accepted
        self._payload = np.where(ok, corrected, self._payload)
        self._t_acc = np.where(ok, time, self._t_acc)
        self._accepted = self._accepted | ok
        return EstimatorState(estimate=est, mean=mean, std=std, accepted=self._accepted.copy(),
                              payload=self._payload.copy(), time_accepted=self._t_acc.copy(),
                              skipped={k: v.copy() for k, v in self._skipped.items()})


def _mean_std(w: Array) -> tuple[float, float]:
    """Mean and standard deviation of a 1-D array, fast.

    ``np.mean(w)``, ``np.std(w)`` of a 1-D array, the same operations (bit for bit) without
    their dispatch overhead (4x faster on the 100-sample window).
    """
    n = w.shape[0]
    mean = np.add.reduce(w) / n
    d = w - mean
    return float(mean), math.sqrt(float(np.add.reduce(d * d) / n))


def _combine_one(weights: list[tuple[int, float, float]], hist: list[tuple[float, float]]
                 ) -> float:
    """:meth:`PayloadEstimator._combine` on a float history (same order of operations)."""
    out = 0.0
    for i, wm, wg in weights:
        if wm:
            out += wm * hist[i][0]
        if wg:
            out += wg * hist[i][1]
    return out


def estimator_from_config(cfg: dict[str, Any], platform: Any, dt: float,
                          payload_range: tuple[float, float] | None = None
                          ) -> PayloadEstimator:
    """Build the estimator of a scenario's ``estimator`` mapping.

    Keys: ``model`` (single_mass | two_mass), ``wf`` (rad/s, ``auto`` = half a decade above
    the highest natural frequency of the payload range, or null), ``window``, ``sigma_m``,
    ``rule``, ``rel_tol``, ``den_fraction``, ``beam_correction`` (bool).
    """
    from flexarm_core.validate import check_keys
    check_keys(cfg, {'model', 'wf', 'window', 'sigma_m', 'rule', 'rel_tol', 'den_fraction',
                     'beam_correction'}, set(), 'estimator')
    link = platform.link
    kind = cfg.get('model', 'single_mass')
    if kind == 'single_mass':
        model = EstimatorModel.single_mass(link.length, link.stiffness)
    elif kind == 'two_mass':
        model = EstimatorModel.two_mass(link.ei, link.length, link.mass / 2)
    else:
        raise ConfigError(f"must be 'single_mass' or 'two_mass', got {kind!r}",
                          key='estimator.model')
    wf = cfg.get('wf', 'auto')
    if wf == 'auto':
        lo = (payload_range or (platform.payload.min, platform.payload.max))[0]
        wf = default_wf(platform.omega0(lo))
    ec = EstimatorConfig(dt=dt, wf=None if wf is None else float(wf),
                         window=cfg.get('window', 100),
                         sigma_m=float(cfg.get('sigma_m', 1e-3)),
                         rule=str(cfg.get('rule', 'relative')),
                         rel_tol=float(cfg.get('rel_tol', 0.15)),
                         den_fraction=float(cfg.get('den_fraction', 0.1)),
                         beam_mass=link.mass if cfg.get('beam_correction', False) else 0.0)
    return PayloadEstimator(model, ec)
