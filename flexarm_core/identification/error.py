"""The method's own error: the experiment replayed on the identified arm (GUM type B)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from flexarm_core.identification.fit import (_delayed, _fit, COULOMB_SIGMAS, FEEDBACK_EXPLAINED,
                                             gauge_noise_std, record_feedback, REPLAYS)
from flexarm_core.identification.results import Estimate, ExperimentData, IdentificationResult
from flexarm_core.identification.signals import _d, _lowpass

Array = NDArray[np.float64]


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
