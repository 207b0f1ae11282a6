"""The fit's signal processing and regressions.

Zero-phase low-pass, five-point derivatives, the ZOH staircase, HAC regression, the
linearity and resonance checks.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


Array = NDArray[np.float64]


RESONANCE_PROMINENCE = 100.0
"""A gauge-spectrum peak standing this many times over the spectrum's median is a
resonance (:func:`resonances`)."""
RESONANCE_POWER = 1e-3
"""A resonance holds at least this fraction of the gauge's power (smaller peaks are the side
lobes of another or noise)."""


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
