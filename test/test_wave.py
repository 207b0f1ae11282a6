"""Chapter 6: wave-absorb and force-wave control, linear and nonlinear arms."""

import math

import pytest

from flexarm_core.control.wave import WaveConfig
from flexarm_core.errors import ConfigError
from flexarm_core.platforms import load_platform
from flexarm_core.scenario import scenario_from_dict


def _run(platform, model, payload, ref, ctrl, duration):
    sc = scenario_from_dict(dict(
        platform=platform, km='thesis', payload=payload, model=model, sample_time=0.002,
        duration=duration, reference=ref, sensors={'encoder': False},
        controller=dict(ctrl, type='wave', a=0.02, compensate_coupling=True)))
    return sc.run()[1]


RAMP1 = dict(type='ramp', target=1.0, slope=1.0)
LINEAR = ('carbon_fibre', {'type': 'single_mass'}, 0.06082)


def test_wave_absorb_reaches_the_target_and_sqrt_km_is_the_best_damping():
    res = {cf: _run(*LINEAR, RAMP1, {'mode': 'absorb', 'c_factor': cf}, 15.0)
           for cf in (0.5, 1.0, 1.41, 2.0)}
    for m in res.values():
        assert abs(m['steady_state_error'][0]) < 1e-5
    ts = {cf: m['settling_time'][0] for cf, m in res.items()}
    mp = {cf: m['overshoot'][0] for cf, m in res.items()}
    # c = sqrt(k m): within 2 % of the fastest settling, with less overshoot than any faster
    # choice; half of it is much slower (Fig. 6.6)
    assert ts[1.0] < 1.02 * min(ts.values())
    assert all(mp[1.0] < mp[cf] for cf in ts if ts[cf] < ts[1.0])
    assert ts[0.5] > 1.3 * ts[1.0]


STEEPNESS = [0.1, 0.25, 0.5, 2.5, None]


def _glass(ctrl, p, damping='relative', payload=0.04376, duration=25.0):
    ref = dict(type='step', target=1.0) if p is None else dict(type='ramp', target=1.0, slope=p)
    return _run('glass_fibre', {'type': 'nonlinear', 'damping_mode': damping, 'substeps': 2},
                payload, ref,
                ctrl, duration)


def test_on_the_nonlinear_arm_wave_absorb_error_grows_with_steepness_force_waves_have_none():
    absorb = [abs(_glass({'mode': 'absorb', 'x1': 'tip_sensor'}, p)['steady_state_error'][0])
              for p in STEEPNESS]
    # p. 153: "for not very demanding trajectories ... smaller than 0.001 radians, but, as we
    # make the trajectory steeper it increases": gentle below 1e-3, the step above it.  (Its
    # size, "around 0.012" printed, is 5.8e-3 here: the report marks that row *differs*.)
    assert absorb[0] < 1e-3
    assert absorb[-1] > 1e-3
    assert all(a <= b * 1.0001 + 1e-12 for a, b in zip(absorb, absorb[1:]))
    force = [abs(_glass({'mode': 'force'}, p)['steady_state_error'][0]) for p in STEEPNESS]
    assert max(force) < 1e-4                               # Fig. 6.15


def test_absolute_damping_leaves_both_schemes_short_of_the_target_by_xi_over_w0():
    # With the damping of (2.67) on the absolute tip velocity the damper takes the momentum
    # m l^2 xi (theta_t(end) - theta_t(0)) out of the arm, so the integral of G_coup over the
    # move is m l^2 xi x 1 rad instead of 0 and the waves stop short by that over Z =
    # sqrt(k m) = m l^2 w0: xi / w0 rad.  w0^2 = alpha (the linear part); the cubic term
    # stiffens the beam while it deflects, so 5 %
    nl = load_platform('glass_fibre').nonlinear
    for mode in ('absorb', 'force'):
        err = _glass({'mode': mode}, 0.5, damping='absolute')['steady_state_error'][0]
        assert err == pytest.approx(nl.xi / math.sqrt(nl.alpha), rel=0.05)


def test_a_second_manoeuvre_removes_the_wave_absorb_error():
    one = _glass({'mode': 'absorb', 'x1': 'tip_sensor'}, None, duration=30.0)
    two = _glass({'mode': 'absorb', 'x1': 'tip_sensor', 'second_move_at': 14.0}, None,
                 duration=30.0)
    assert abs(two['steady_state_error'][0]) < 0.05 * abs(one['steady_state_error'][0])


def _settling_bound(platform, payload):
    # the 1 s ramp, then the wave absorbed within about a period of the first mode: 1.25
    # periods of w0 (2.41) at the actual payload bound it (0.3-1.06 used here)
    w0 = load_platform(platform).omega0(payload)
    return 1.0 + 1.25 * 2 * math.pi / w0


@pytest.mark.parametrize('payload', [0.02, 0.0438, 0.1, 0.2])
def test_force_waves_designed_for_43_8_g_reach_the_target_for_20_to_200_g(payload):
    m = _run(*LINEAR[:2], payload, RAMP1, {'mode': 'force', 'model_payload': 0.0438}, 20.0)
    # no steady-state error (Fig. 6.15): what remains is float rounding (1e-13 here)
    assert abs(m['steady_state_error'][0]) < 1e-10
    assert m['settling_time'][0] < _settling_bound('carbon_fibre', payload)


@pytest.mark.parametrize('payload', [0.044, 0.07, 0.101])
def test_force_waves_on_the_nonlinear_arm_for_44_to_101_g(payload):
    m = _glass({'mode': 'force', 'model_payload': 0.0438}, 1.0, payload=payload,
               duration=30.0)
    assert abs(m['steady_state_error'][0]) < 1e-10
    assert m['settling_time'][0] < _settling_bound('glass_fibre', payload)


def test_impedance_sweep_is_best_near_sqrt_km():
    res = {zf: _run(*LINEAR, RAMP1, {'mode': 'force', 'z_factor': zf}, 10.0)
           for zf in (0.5, 0.7071, 1.0, 1.4142, 2.0)}
    ts = {zf: m['settling_time'][0] for zf, m in res.items()}
    assert min(ts, key=ts.get) == 1.0
    assert res[1.0]['overshoot'][0] < 0.01


@pytest.mark.parametrize('field', ['m', 'k', 'c', 'z'])
def test_non_positive_wave_parameters_are_refused(field):
    values = dict(mode='absorb', m=0.04, k=0.35, c=0.12, z=0.12, c_e=0.35)
    values[field] = 0.0
    with pytest.raises(ConfigError, match=rf'controller\.{field}: must be > 0'):
        WaveConfig(**values)


def test_a_linear_element_at_the_actuator_removes_the_wave_absorb_error():
    # section 6.5.1: X1 measured at the far end of a linear element (J_a = m l^2,
    # k_a = J_a alpha) in front of the nonlinear beam
    j_a = 0.04376 * 1.0 ** 2
    k_a = j_a * 8.7907
    plain = _glass({'mode': 'absorb', 'x1': 'tip_sensor'}, None)
    chain = _run('glass_fibre', {'type': 'nonlinear_chain', 'substeps': 2}, 0.04376,
                 dict(type='step', target=1.0),
                 {'mode': 'absorb', 'm': j_a, 'k': k_a, 'c_e': k_a}, 25.0)
    assert abs(chain['steady_state_error'][0]) < 0.05 * abs(plain['steady_state_error'][0])
