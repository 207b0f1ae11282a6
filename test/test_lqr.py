"""The lqr controller: gains against scipy's Riccati solutions, the loop over the payloads."""

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from flexarm_core.control.lqr import design_lqr
from flexarm_core.errors import ConfigError
from flexarm_core.models.lumped import single_mass_model
from flexarm_core.platforms import load_platform
from flexarm_core.scenario import load_scenario, scenario_from_dict
from flexarm_core.trajectory import PolynomialTrajectory

PAYLOADS = (0.02134, 0.06082, 0.09982, 0.15023, 0.19992)


@pytest.fixture(scope='module')
def carbon():
    return load_platform('carbon_fibre')


def test_the_regulator_and_kalman_gains_solve_their_riccati_equations(carbon):
    g = design_lqr(carbon, 0.06082, 0.002, q_tip=1e3, q_deflection=1e3, q_velocity=1.0, r=1.0,
                   process_noise=1e-2, gauge_std=1e-3, tip_noise=1e-4, km=0.226)
    a, b = g['ad'], g['bd'][:, None]
    model = single_mass_model(carbon, 0.06082)
    names = model.output_names
    ct, cm, cw = (model.c[names.index(k)] for k in ('theta_t', 'theta_m', 'omega_m'))
    q = 1e3 * np.outer(ct, ct) + 1e3 * np.outer(cm - ct, cm - ct) + np.outer(cw, cw)
    p = solve_discrete_are(a, b, q, np.array([[1.0]]))
    k = np.linalg.solve(1.0 + b.T @ p @ b, b.T @ p @ a)[0]
    np.testing.assert_allclose(g['k'], k, rtol=1e-6)
    # the filter: a priori covariance from the dual Riccati equation, M = P C'(C P C' + R)^-1
    c = g['c']
    rn = np.diag([carbon.sensors.encoder_resolution ** 2 / 12, 1e-6])
    qn = 1e-2 * (b @ b.T) + 1e-4 * np.diag([0.0, 0.0, 0.0, 1.0])
    pe = solve_discrete_are(a.T, c.T, qn, rn)
    np.testing.assert_allclose(g['m'], pe @ c.T @ np.linalg.inv(c @ pe @ c.T + rn), rtol=1e-5,
                               atol=1e-12)
    assert np.max(np.abs(g['poles'])) < 1 and np.max(np.abs(g['observer_poles'])) < 1


def _closed_loop_radius(carbon, g, m):
    """Spectral radius of plant (payload m) + filter + regulator, assembled here."""
    import control
    model = single_mass_model(carbon, m)
    b = model.b[:, :1] * 0.226 / carbon.actuator.km
    d = control.c2d(control.ss(model.a, b, model.c, np.zeros((model.c.shape[0], 1))), 0.002)
    a_p, b_p = np.asarray(d.A), np.asarray(d.B)[:, 0]
    names = model.output_names
    c_p = np.vstack([model.c[names.index('theta_m')], model.c[names.index('g_coup')]])
    k, mk = g['k'], g['m']
    f = (np.eye(4) - mk @ g['c']) @ (g['ad'] - np.outer(g['bd'], k))
    z = np.block([[a_p - np.outer(b_p, k) @ mk @ c_p, -np.outer(b_p, k) @ f],
                  [mk @ c_p, f]])
    return float(np.max(np.abs(np.linalg.eigvals(z))))


def test_designed_at_the_nominal_payload_the_loop_is_stable_from_21_to_200_g(carbon):
    g = design_lqr(carbon, 0.06082, 0.002, km=0.226)
    for m in PAYLOADS:
        assert _closed_loop_radius(carbon, g, m) < 1, m
    # and the simulated arm reaches the target at every payload (steady state after 4 s:
    # the slowest closed-loop mode, radius <= 0.9977 per 2 ms, has decayed by e^-4)
    for m in PAYLOADS:
        sc = scenario_from_dict(dict(
            platform='carbon_fibre', km='thesis', payload=m, model={'type': 'single_mass'},
            sample_time=0.002, duration=4.0, sensors={'encoder': False},
            reference=dict(type='polynomial', target=1.0, tf=1.0, alpha=9.0, delta=1600.0),
            controller=dict(type='lqr', design_payload=0.06082)))
        _, met = sc.run()
        assert abs(met['steady_state_error'][0]) < 0.02, m


def test_at_the_design_payload_the_tip_follows_the_trajectory_within_half_a_sample(carbon):
    # The feedforward is the model's exact inversion (3.6)-(3.8), held over each 2 ms sample;
    # the tip error stays below the half-sample lag of the move, dt/2 max|theta_r'|
    traj = PolynomialTrajectory(9.0, 1600.0, 1.0, 1.0)
    vmax = float(np.max(np.abs(traj.derivatives(np.linspace(0, 1, 2001))[:, 1])))
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=0.06082, model={'type': 'single_mass'},
        sample_time=0.002, duration=3.0, sensors={'encoder': False},
        reference=dict(type='polynomial', target=1.0, tf=1.0, alpha=9.0, delta=1600.0),
        controller=dict(type='lqr')))
    _, met = sc.run()
    assert met['max_tracking_error'][0] < 0.001 * vmax
    assert abs(met['steady_state_error'][0]) < 1e-6


def test_the_lqr_controller_is_refused_on_the_analog_loop_and_with_bad_weights():
    def build(**extra):
        scenario_from_dict(dict(
            platform='carbon_fibre', payload=0.06082, model={'type': 'single_mass'},
            sample_time=0.002, duration=1.0, reference=dict(type='step', target=1.0),
            controller=dict(type='lqr', **extra))).build_controller()
    with pytest.raises(ConfigError, match=r'controller\.inner_loop: the lqr controller runs '
                                          r'digital only'):
        build(inner_loop='analog')
    with pytest.raises(ConfigError, match=r'controller\.q_tip: must be > 0'):
        build(q_tip=0.0)
    with pytest.raises(ConfigError, match=r'controller\.r: must be > 0'):
        build(r=-1.0)


def test_the_kalman_estimate_error_is_within_its_predicted_covariance(carbon):
    # The plant as the filter assumes it (the design model, noise on V and on the tip velocity,
    # Gaussian sensor noise of the assumed variances): the a posteriori error covariance is
    # P+ = (I - M C) P.  20000 samples of a correlated error: each state's error variance
    # within 15 % of its prediction (the sampling error of a variance over ~1000 independent
    # stretches is ~5 %)
    from flexarm_core.control.base import Measurement
    from flexarm_core.scenario import ControllerContext
    from flexarm_core.control.lqr import LqrController
    from scipy.linalg import solve_discrete_are
    ctx = ControllerContext(carbon, 0.06082, 0.002, None, None)
    ctrl = LqrController.from_config({'type': 'lqr', 'km': 'thesis', 'process_noise': 1e-2,
                                      'tip_noise': 1e-4, 'gauge_std': 1e-3}, ctx)
    ctrl.reset(1)
    g = ctrl.gains
    a, b, c = g['ad'], g['bd'], g['c']
    rn = np.diag([carbon.sensors.encoder_resolution ** 2 / 12, 1e-6])
    qn = 1e-2 * np.outer(b, b) + 1e-4 * np.diag([0.0, 0.0, 0.0, 1.0])
    p = solve_discrete_are(a.T, c.T, qn, rn)
    post = (np.eye(4) - g['m'] @ c) @ p
    rng = np.random.default_rng(7)
    x = np.zeros(4)
    errs = []
    ref = np.zeros(5)
    for k in range(20000):
        y = c @ x + rng.multivariate_normal(np.zeros(2), rn)
        u = ctrl.command(Measurement(k * 0.002, np.array([y[0]]), np.array([y[1]])), ref)[0]
        errs.append(ctrl._x[0] - x)
        w = rng.multivariate_normal(np.zeros(4), qn)
        x = a @ x + b * u + w
    e = np.array(errs[1000:])
    np.testing.assert_allclose(e.var(axis=0), np.diag(post), rtol=0.15)


def test_the_kalman_filter_is_matched_to_the_gauge_noise_the_scenario_simulates(carbon):
    # gauge_std 0 (the default): the scenario's gauge noise.  The filter gain from the DARE
    # of the study's noise (strain variance 1e-5 N^2 m^2, Table 5.7), solved here
    from flexarm_core.study.peers import scenario_for, STRAIN_VARIANCE

    def built(**extra):
        data = scenario_for({'type': 'lqr', 'design_payload': 0.06082, **extra},
                            (0.06082,), 1)
        return scenario_from_dict(data).build_controller()
    ctrl = built()
    assert ctrl.settings['gauge_std'] == pytest.approx(np.sqrt(STRAIN_VARIANCE), rel=1e-12)
    g = ctrl.gains
    rn = np.diag([carbon.sensors.encoder_resolution ** 2 / 12, STRAIN_VARIANCE])
    qn = 1e-2 * np.outer(g['bd'], g['bd']) + 1e-4 * np.diag([0.0, 0.0, 0.0, 1.0])
    p = solve_discrete_are(g['ad'].T, g['c'].T, qn, rn)
    m = p @ g['c'].T @ np.linalg.inv(g['c'] @ p @ g['c'].T + rn)
    np.testing.assert_allclose(g['m'], m, rtol=1e-6, atol=1e-12)
    # a value in the mapping is used as given; a noise-free scenario gets the 1e-3 N m floor
    assert built(gauge_std=2e-3).settings['gauge_std'] == 2e-3
    quiet = scenario_from_dict({**scenario_for({'type': 'lqr'}, (0.06082,), 1),
                                'noise': {'strain_std': 0.0}})
    assert quiet.build_controller().settings['gauge_std'] == 1e-3
    with pytest.raises(ConfigError, match=r'controller\.gauge_std: must be >= 0'):
        built(gauge_std=-1e-3)


def test_integral_action_leaves_no_steady_tip_error_under_a_constant_shaft_torque():
    # a constant 0.2 N m on the motor shaft, the arm held at 0: the servo LQR integrates the
    # measured tip error (encoder - gauge / c) to zero, so the true tip settles within the
    # encoder's quantisation (res / 2: the static tip is the quantised motor angle's) of the
    # target; without it the regulator leaves an offset.  Every 2 ms sample of the last 1 s
    from flexarm_core.simulation import simulate

    def settled(q_integral):
        sc = load_scenario('lqr_carbon', ['reference={type: step, start: 0.0, target: 0.0}',
                                          'duration=8.0', 'noise={strain_std: 0.0}',
                                          f'controller.q_integral={q_integral}'])
        res = simulate(sc.build_plant(), sc.build_controller(), sc.build_reference(), 8.0,
                       sc.sample_time, sc.sensors(), sc.platform.actuator.v_max,
                       disturbance_torque=0.2)
        return res.theta_t[0, -500:], sc.platform.sensors.encoder_resolution
    with_i, res = settled(1e3)
    without, _ = settled(0.0)
    assert np.max(np.abs(with_i)) <= res / 2
    assert abs(np.mean(without)) > 10 * res / 2
    with pytest.raises(ConfigError, match=r'controller\.q_integral: must be >= 0'):
        load_scenario('lqr_carbon', ['controller.q_integral=-1.0']).build_controller()
