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

import numpy as np
from numpy.typing import NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.identification.error import method_error
from flexarm_core.identification.experiment import (BAND_POINTS, check_feasible,
                                                    identification_reference,
                                                    IdentificationReference, MARGIN_DEFLECTION,
                                                    MARGIN_VOLTAGE, predicted_peaks,
                                                    REFERENCE_KEYS, STIFFNESS_ERROR)
from flexarm_core.identification.fit import (_fit, BEAMS, clamped_frequency, COULOMB_SIGMAS,
                                             FEEDBACK_EXPLAINED, FEEDBACK_GAUGE_GAIN,
                                             FEEDBACK_HIGHPASS, FIT_WARN, gauge_noise_std,
                                             identifiability_warnings, identified_platform,
                                             MAX_DELAY_S, MAX_REPLAYS, MIN_INDEPENDENT,
                                             NONLINEAR_T, record_feedback, REL_STD_WARN, REPLAYS,
                                             saturation_fraction, SATURATION_WARN,
                                             SECOND_MODE_POWER, tip_mass_for)
from flexarm_core.identification.results import Estimate, ExperimentData, IdentificationResult
from flexarm_core.identification.signals import (EIV_BOUND, hac_regression, linearity_check,
                                                 motor_cutoff_for, MOTOR_CUTOFFS, RESONANCE_POWER,
                                                 RESONANCE_PROMINENCE, resonances, zoh_at_samples)
from flexarm_core.platforms import Platform
from flexarm_core.validate import non_negative_int

Array = NDArray[np.float64]

__all__ = [
    'BAND_POINTS', 'BEAMS', 'check_feasible', 'clamped_frequency', 'COULOMB_SIGMAS', 'EIV_BOUND',
    'Estimate', 'ExperimentData', 'FEEDBACK_EXPLAINED', 'FEEDBACK_GAUGE_GAIN', 'FEEDBACK_HIGHPASS',
    'FIT_WARN', 'gauge_noise_std', 'hac_regression', 'identifiability_warnings',
    'identification_reference', 'IdentificationReference', 'IdentificationResult',
    'identified_platform', 'identify', 'linearity_check', 'MARGIN_DEFLECTION', 'MARGIN_VOLTAGE',
    'MAX_DELAY_S', 'MAX_REPLAYS', 'method_error', 'MIN_INDEPENDENT', 'motor_cutoff_for',
    'MOTOR_CUTOFFS', 'NONLINEAR_T', 'predicted_peaks', 'record_feedback', 'REFERENCE_KEYS',
    'REL_STD_WARN', 'REPLAYS', 'RESONANCE_POWER', 'RESONANCE_PROMINENCE', 'resonances',
    'saturation_fraction', 'SATURATION_WARN', 'SECOND_MODE_POWER', 'STIFFNESS_ERROR',
    'tip_mass_for', 'zoh_at_samples',
]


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
