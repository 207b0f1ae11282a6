"""The two regressions of the fit (link and motor) and what derives from them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.identification.results import Estimate, ExperimentData, IdentificationResult
from flexarm_core.identification.signals import (_d, _lowpass, _noise_gain, EIV_BOUND,
                                                 hac_regression, linearity_check, motor_cutoff_for,
                                                 resonances, zoh_at_samples)
from flexarm_core.platforms import Platform
from flexarm_core.validate import positive

Array = NDArray[np.float64]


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
