"""Chapter 3 simulations: inversion on the single-mass plant (Figs. 3.13-3.14, 3.20)."""

import numpy as np
import pytest

from flexarm_core.inversion import beam_inversion, system_inversion
from flexarm_core.scenario import scenario_from_dict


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


def test_system_inversion_tracks_the_trajectory_within_2e_5_rad():
    err, m = _tracking(_scenario('system'))
    assert err < 2e-5
    assert m['residual_vibration'][0] < 2e-5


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


def test_inversion_formulas_3_6_and_3_8():
    d = np.array([0.3, 1.2, 4.0, -20.0, 1600.0])
    w0, a = 7.3, 0.00888
    assert beam_inversion(d, w0) == pytest.approx(0.3 + 4.0 / w0 ** 2)
    expected = (a ** 2 / w0 ** 2 * 1600 + 2 * a / w0 ** 2 * (-20) + (a ** 2 + 1 / w0 ** 2) * 4
                + 2 * a * 1.2 + 0.3)
    assert system_inversion(d, w0, a) == pytest.approx(expected, rel=1e-12)
