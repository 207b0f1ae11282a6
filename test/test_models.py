"""Chapter 2 models against analytic results and the thesis' transfer functions."""

from dataclasses import replace
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexarm_core.control.motor import gains_from_a, MotorPD, MotorPDConfig, MotorPDController
from flexarm_core.models import (distributed_model, lumped_model, mode_frequencies,
                                 nonlinear_model, single_mass_model, two_mass_model,
                                 two_mass_state_space, two_mass_transfer_functions)
from flexarm_core.models.lumped import clamped_frequencies, free_frequencies
from flexarm_core.models.two_mass_tf import two_mass_constants
from flexarm_core.platforms import load_platform
from flexarm_core.sensors import Encoder, StrainCalibration, StrainGauge
from flexarm_core.simulation import SensorSetup, simulate
from flexarm_core.trajectory.reference import Ramp, Step

from helpers import cantilever_tip, zero_crossing_frequency


def _ideal_sensors(platform):
    g = StrainGauge.for_platform(platform, 0.0)
    return SensorSetup(Encoder(0.0), g, StrainCalibration(g.gain), 0)


def _pd(platform, a, compensate=True, dt=0.002):
    act = platform.actuator
    g = gains_from_a(act.jm, act.nu, act.km, a)
    return MotorPDController(MotorPD(MotorPDConfig(g.kpm, g.kvm, act.nr, act.km, dt,
                                                   compensate_coupling=compensate)))


@pytest.mark.parametrize('name,payload', [('carbon_fibre', 0.06082), ('glass_fibre', 0.04376)])
def test_single_mass_free_oscillation_has_the_frequency_of_2_41(name, payload):
    p = load_platform(name)
    # the tip stiffness from the elastica under a small tip force (numerical integration,
    # not the closed form 3 E Iz / l^3): its deflection is linear in the load to 1e-8
    load = 1e-4
    _, y = cantilever_tip(load)
    ei, length = p.link.youngs_modulus * p.link.iz, p.link.length
    stiffness = (load * ei / length ** 2) / (y * length)             # F / tip deflection
    w0 = math.sqrt(stiffness / payload)
    model = single_mass_model(p, payload)
    assert model.info['omega0'] == pytest.approx(w0, rel=1e-7)
    # the motor loop with coupling compensation (2.4) holds theta_m exactly at rest, so the
    # tip released from a 0.05 rad deflection oscillates at w0 of (2.40)
    x0 = model.initial_state(0.0, 0.05)
    res = simulate(model, _pd(p, 0.02), Step(0.0), 10.0, 0.002, _ideal_sensors(p),
                   p.actuator.v_max, inner_loop='analog', x0=x0)
    assert np.max(np.abs(res.theta_m)) < 1e-12
    w = zero_crossing_frequency(res.t, res.theta_t[0])
    assert w == pytest.approx(w0, rel=1e-3)


def test_two_mass_transfer_functions_equal_the_state_space_at_20_frequencies():
    gamma, rho, delta = 150.0, 40.0, 900.0
    a, b = two_mass_state_space(gamma, rho, delta)
    tfs = two_mass_transfer_functions(gamma, rho, delta)
    for w in np.logspace(-1, 2.5, 20):
        s = 1j * w
        x = np.linalg.solve(s * np.eye(6) - a, b[:, 0])
        for i, key in enumerate(('theta_1', 'theta_t', 'theta_g')):
            num, den = tfs[key]
            assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(x[i], rel=1e-9)


def test_two_mass_hub_model_reproduces_2_49_and_2_52(carbon):
    p = replace(carbon, payload=replace(carbon.payload, inertia=2e-5))
    model = two_mass_model(p, 0.06082)
    m1, mt = p.link.mass / 2, 0.06082 + p.link.mass / 4
    gamma, rho, delta = two_mass_constants(p.link.ei, p.link.length, m1, mt, 2e-5)
    tfs = two_mass_transfer_functions(gamma, rho, delta, p.link.ei, p.link.length)
    for w in np.logspace(-0.5, 3, 20):
        s = 1j * w
        th_m = model.frequency_response(s, 'theta_m')[0]
        for key, out in (('theta_t', 'theta_t'), ('g_coup', 'g_coup')):
            num, den = tfs[key]
            ratio = model.frequency_response(s, out)[0] / th_m
            assert ratio == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-7)


def test_two_mass_tends_to_the_massless_model_as_jp_and_m1_vanish():
    ei, ell, mt = 0.37, 0.7, 0.06
    c = 3 * ei / ell
    w0sq = c / (mt * ell ** 2)
    gamma, rho, delta = two_mass_constants(ei, ell, 1e-9, mt, 1e-13)
    tfs = two_mass_transfer_functions(gamma, rho, delta, ei, ell)
    for w in (0.5, 3.0, 20.0):
        s = 1j * w
        num, den = tfs['theta_t']
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(w0sq / (s ** 2 + w0sq),
                                                                        rel=1e-5)
        num, den = tfs['g_coup']
        # (2.37): G = c (theta_m - theta_t) = c s^2 / (s^2 + w0^2) theta_m
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(
            c * s ** 2 / (s ** 2 + w0sq), rel=1e-5)


def test_lumped_and_distributed_models_converge_to_the_same_first_frequency(carbon):
    dist = distributed_model(carbon, 0.06082, modes=4)
    w_dist = free_frequencies(dist)[0]
    w_lump = [free_frequencies(lumped_model(carbon, 0.06082, n))[0] for n in (1, 2, 4, 8, 16)]
    errors = [abs(w - w_dist) / w_dist for w in w_lump]
    assert all(e2 <= e1 for e1, e2 in zip(errors, errors[1:]))
    assert errors[-1] < 0.01
    # clamped hub (motor held): same convergence
    beta, w_cl, _ = mode_frequencies(carbon.link.ei, carbon.link.mass / 0.7, 0.7, math.inf,
                                     0.06082, 0.0, 1)
    w_lump_cl = clamped_frequencies(lumped_model(carbon, 0.06082, 16))[0]
    assert w_lump_cl == pytest.approx(w_cl[0], rel=0.01)


@pytest.mark.parametrize('hub,expected', [
    (math.inf, (1.8751, 4.6941, 7.8548)),      # clamped-free
    (1e-9, (3.9266, 7.0686, 10.2102)),         # pinned-free
])
def test_distributed_modes_without_payload_match_euler_bernoulli(hub, expected):
    beta, _, _ = mode_frequencies(1.0, 1.0, 1.0, hub, 0.0, 0.0, 3)
    np.testing.assert_allclose(beta, expected, rtol=5e-3)
    # and a large but finite hub converges to the clamped values
    if math.isinf(hub):
        beta_big, _, _ = mode_frequencies(1.0, 1.0, 1.0, 1e7, 0.0, 0.0, 3)
        np.testing.assert_allclose(beta_big, expected, rtol=5e-3)


def test_distributed_state_space_poles_are_the_mode_frequencies(carbon):
    p = replace(carbon, actuator=replace(carbon.actuator, nu=0.0))
    d = distributed_model(p, 0.06082, modes=3)
    w = np.sort(np.abs(d.eigenvalues().imag))[::2][1:]
    np.testing.assert_allclose(w, d.info['omega'], rtol=1e-9)


def _energy(model, x):
    n = model.n_states // 2
    m, k = model.info['mass_matrix'], model.info['stiffness_matrix']
    q, v = x[..., :n], x[..., n:]
    return 0.5 * np.einsum('...i,ij,...j', v, m, v) + 0.5 * np.einsum('...i,ij,...j', q, k, q)


@pytest.mark.parametrize('builder', ['single', 'two', 'lumped4', 'distributed'])
def test_undamped_linear_plant_conserves_energy_over_10_s(carbon, builder):
    p = replace(carbon, actuator=replace(carbon.actuator, nu=0.0),
                payload=replace(carbon.payload, inertia=1e-5))
    model = {'single': lambda: single_mass_model(p),
             'two': lambda: two_mass_model(p),
             'lumped4': lambda: lumped_model(p, n=4),
             'distributed': lambda: distributed_model(p, modes=3)}[builder]()
    step = model.stepper(0.002)
    x = model.initial_state(0.0, 0.1)
    x[model.n_states // 2] = 0.3     # spin the hub too
    e0 = _energy(model, x)
    u = np.zeros(2)
    for _ in range(5000):
        x = step(x, u)
    assert abs(_energy(model, x) - e0) / e0 < 1e-9


@pytest.mark.parametrize('mode', ['absolute', 'relative'])
def test_nonlinear_model_without_nonlinearity_equals_the_linear_model_2_63(glass, mode):
    nl = nonlinear_model(glass, 0.04376, damping_mode=mode, beta=0.0, gamma=0.0)
    c = nl.alpha * 0.04376 * glass.link.length ** 2
    lin = single_mass_model(glass, 0.04376, stiffness=c, damping=nl.xi, damping_mode=mode)
    ref = Ramp(1.0, 1.0, t0=0.1)
    runs = [simulate(m, _pd(glass, 0.02), ref, 4.0, 0.002, _ideal_sensors(glass),
                     glass.actuator.v_max) for m in (nl, lin)]
    np.testing.assert_allclose(runs[0].theta_t, runs[1].theta_t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(runs[0].outputs['g_coup'], runs[1].outputs['g_coup'],
                               rtol=0, atol=1e-9)


def test_nonlinear_rk4_agrees_with_a_tight_adaptive_integrator(glass):
    nl = nonlinear_model(glass, 0.04376)
    x0 = nl.initial_state(0.0, 0.3)
    u = np.array([0.3, 0.0])
    step = nl.stepper(0.002)
    x = x0.copy()
    for _ in range(500):
        x = step(x, u)
    sol = solve_ivp(lambda t, y: nl.f(t, y, u), (0, 1.0), x0, method='DOP853', rtol=1e-12,
                    atol=1e-13)
    np.testing.assert_allclose(x, sol.y[:, -1], rtol=0, atol=1e-9)


@pytest.mark.parametrize('load,tol', [(0.3, 1e-5), (0.6, 3e-5), (1.0, 3e-4), (1.5, 1e-3)])
def test_nonlinear_tip_radius_follows_the_elastica_as_2_66_claims(glass, load, tol):
    # (2.66) is the thesis' fit of its own simulations of the large-deflection beam: the
    # elastica (helpers.cantilever_tip) at the tip angle d it gives must have the radius
    # l cos(0.4462 d) of the model; the fit's error grows with d (1e-5 at 0.1 rad, 7e-4 at
    # 0.43 rad: the tolerances, per load)
    x, y = cantilever_tip(load)
    d, rho = math.atan2(y, x), math.hypot(x, y)
    nl = nonlinear_model(glass)
    out = nl.output(nl.initial_state(0.0, d), np.zeros(2))
    assert abs(out[1] - out[0]) == pytest.approx(d, rel=1e-12)       # the state asked for
    assert out[5] / glass.link.length == pytest.approx(rho, rel=tol)


@pytest.mark.parametrize('a', [0.00888, 0.02])
def test_inner_pd_tuned_with_a_gives_a_critically_damped_response(carbon, a):
    # analog inner loop with coupling compensation: theta_m / theta_rm = 1/(a s + 1)^2
    model = single_mass_model(carbon)
    res = simulate(model, _pd(carbon, a), Step(0.5), 1.0, 0.002, _ideal_sensors(carbon),
                   100.0, inner_loop='analog')
    t = res.t
    expected = 0.5 * (1 - (1 + t / a) * np.exp(-t / a))
    np.testing.assert_allclose(res.theta_m[0], expected, rtol=0, atol=1e-6)


def _coulomb_run(tmp_path, friction, compensation):
    import yaml
    from flexarm_core.paths import config_dir
    from flexarm_core.scenario import scenario_from_dict
    data = yaml.safe_load((config_dir() / 'platforms' / 'carbon_fibre.yaml').read_text())
    data['actuator']['coulomb'] = friction
    path = tmp_path / f'carbon_{friction}.yaml'
    path.write_text(yaml.safe_dump(data))
    sc = scenario_from_dict(dict(
        platform=str(path), km='thesis', payload=0.06082, model={'type': 'single_mass'},
        sample_time=0.002, duration=2.0, sensors={'encoder': False},
        reference=dict(type='ramp', target=5.0, slope=1.0),
        controller=dict(type='motor_pd', a=0.02, compensate_coupling=True,
                        coulomb=compensation)))
    res, _ = sc.run()
    return res.t, res.theta_m[0]


def test_coulomb_compensation_2_3_cancels_the_friction_of_a_moving_motor(tmp_path):
    # section 3.5: the rig's Coulomb friction counterbalanced by V_Coul = 0.5 V, i.e. a
    # friction torque of 0.5 V x Km = 0.113 N m (motor side, Km = 0.226 as the thesis)
    tc = 0.5 * 0.226
    t, ideal = _coulomb_run(tmp_path, 0.0, 0.0)
    _, raw = _coulomb_run(tmp_path, tc, 0.0)
    _, comp = _coulomb_run(tmp_path, tc, tc)
    # uncompensated, the friction torque adds a steady ramp lag Tc / (nr Km Kpm): with the
    # thesis' Kpm = 0.760 at a = 0.02 s (chapter 3) 0.01316 rad (to the 3 printed digits)
    assert ideal[-1] - raw[-1] == pytest.approx(tc / (50 * 0.226 * 0.760), rel=1e-3)
    # compensated, the motor moves as without friction: the same run to rounding (at rest,
    # the first sample, neither friction nor compensation has a sign)
    np.testing.assert_allclose(comp, ideal, rtol=0, atol=1e-12)
