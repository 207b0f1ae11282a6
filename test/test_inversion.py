"""Chapter 3 simulations: inversion on the single-mass plant (Figs. 3.13-3.14, 3.20)."""

import numpy as np
import pytest

from flexarm_core.scenario import scenario_from_dict
from flexarm_core.trajectory.inversion import beam_inversion, system_inversion


def _scenario(inversion, compensate=True, payload=0.06082, model_payload=None, hold='exact',
              inner='analog', duration=3.0):
    ctrl = dict(type='open_loop', a=0.00888, compensate_coupling=compensate,
                inversion=inversion, inner_loop=inner)
    if model_payload is not None:
        ctrl['payload'] = model_payload
    return scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=payload, model={'type': 'single_mass'},
        sample_time=0.002, duration=duration, hold=hold,
        reference=dict(type='polynomial', target=1.0, tf=1.0, alpha=9, delta=1600, t0=0.1),
        controller=ctrl, sensors={'encoder': False}))


def _tracking(sc):
    res, metrics = sc.run()
    return np.max(np.abs(res.reference[:, 0] - res.theta_t[0])), metrics


def test_system_inversion_tracks_the_trajectory_within_2e_5_rad_and_to_rounding():
    err, m = _tracking(_scenario('system'))
    # the thesis' bound (section 3.4.2: "lesser than 2e-5 rad") ...
    assert err < 2e-5
    assert m['residual_vibration'][0] < 2e-5
    # ... and the method's: the exact inverse on the linear plant, integrated exactly
    # between samples (analog loop, exact hold), leaves float rounding (2.6e-15 here)
    assert err < 1e-12


def test_without_coupling_compensation_system_inversion_degrades_to_about_1_6e_4():
    err, _ = _tracking(_scenario('system', compensate=False))
    assert 1e-4 < err < 2.5e-4


def test_beam_inversion_lags_without_residual_vibration_and_no_inversion_vibrates():
    err_b, m_b = _tracking(_scenario('beam'))
    err_n, m_n = _tracking(_scenario('none'))
    # lag of the motor loop: ~2 a times the peak velocity of the trajectory
    assert 0.01 < err_b < 0.05
    assert m_b['residual_vibration'][0] < 1e-4
    assert m_n['residual_vibration'][0] > 100 * m_b['residual_vibration'][0]
    assert m_n['residual_vibration'][0] > 0.05


@pytest.mark.parametrize('ratio', [0.9, 1.1])
def test_ten_percent_payload_error_leaves_a_residual_oscillation_like_fig_3_20(ratio):
    _, m = _tracking(_scenario('system', payload=0.06082 * ratio, model_payload=0.06082,
                               duration=4.0))
    assert 0.01 < m['residual_vibration'][0] < 0.035


def test_digital_inner_loop_tracks_within_the_sampling_error():
    # the 2 ms digital PD on the sampled reference: ~1e-4 rad, still no visible vibration
    err, m = _tracking(_scenario('system', hold='zoh', inner='digital'))
    assert err < 5e-4


def _sine(w, t):
    """Derivatives 0..4 of sin(w t)."""
    return np.stack([np.sin(w * t), w * np.cos(w * t), -w ** 2 * np.sin(w * t),
                     -w ** 3 * np.cos(w * t), w ** 4 * np.sin(w * t)], axis=-1)


@pytest.mark.parametrize('w', [2.0, 13.0, 40.0])
def test_the_inversions_are_the_inverse_transfer_functions_3_6_and_3_8(w):
    # on theta_t = sin(w t) an inversion is its inverse transfer function evaluated at j w
    # (a phasor, not the expanded derivative sums of the code): the beam 1 / (1 + s^2/w0^2)
    # of (2.39), and with the motor loop 1 / (1 + a s)^2 of the critically damped PD (3.8)
    w0, a = 7.3, 0.00888
    t = np.linspace(0.0, 2.0, 57)
    beam = (1 - w ** 2 / w0 ** 2) * np.sin(w * t)
    system = ((1 - w ** 2 / w0 ** 2) * (1 + 1j * a * w) ** 2 * np.exp(1j * w * t)).imag
    np.testing.assert_allclose(beam_inversion(_sine(w, t), w0), beam, rtol=0, atol=1e-12 * w ** 2)
    np.testing.assert_allclose(system_inversion(_sine(w, t), w0, a), system, rtol=0,
                               atol=1e-12 * w ** 4)


def test_the_system_inverted_reference_through_motor_loop_and_beam_gives_the_tip_path():
    # an independent simulation (scipy's adaptive integrator, the ODEs written here): the
    # motor loop theta_m'' = (theta_rm - 2 a theta_m' - theta_m) / a^2 and the beam
    # theta_t'' = w0^2 (theta_m - theta_t) (2.39), driven by (3.8) of theta_t = sin(w t),
    # started on that path, follow it to the integrator's tolerance
    from scipy.integrate import solve_ivp
    w0, a, w = 7.3, 0.00888, 5.0

    def rhs(t, z):
        th_m, v_m, th_t, v_t = z
        ref = float(system_inversion(_sine(w, np.array(t)), w0, a))
        return [v_m, (ref - 2 * a * v_m - th_m) / a ** 2, v_t, w0 ** 2 * (th_m - th_t)]
    d0 = _sine(w, np.array(0.0))
    z0 = [float(beam_inversion(d0, w0)), float(d0[1] + d0[3] / w0 ** 2), 0.0, w]
    sol = solve_ivp(rhs, [0, 3], z0, rtol=1e-11, atol=1e-13, dense_output=True,
                    method='DOP853')
    t = np.linspace(0, 3, 301)
    np.testing.assert_allclose(sol.sol(t)[2], np.sin(w * t), atol=1e-8)
