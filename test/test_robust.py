"""Chapter 4: robust strain-feedback loop, its analysis, and the PD/PID baselines."""

import math

import numpy as np
import pytest

from flexarm_core.control.motor import gains_from_a, MotorPDConfig
from flexarm_core.control.pid import (max_real, pd_characteristic, pid_characteristic,
                                      tune_closest)
from flexarm_core.control.robust import (characteristic_polynomial, check_robust,
                                         closed_loop_poles, dominant_poles,
                                         motor_time_constants, nyquist_conditions,
                                         RobustConfig, routh_conditions, routh_stable)
from flexarm_core.errors import ConfigError, UnstableError
from flexarm_core.models import single_mass_model
from flexarm_core.platforms import load_platform
from flexarm_core.scenario import scenario_from_dict
from flexarm_core.simulation import analog_servo
from flexarm_core.trajectory import delta_min

A = 0.0278
PAYLOADS = [1.0, 2.0, 3.0, 4.0, 5.0]


@pytest.fixture(scope='module')
def dural():
    return load_platform('duraluminium_ch4')


def test_ideal_scheme_makes_the_tip_follow_the_reference_for_every_payload(dural):
    # Re = 1/M = (1 + a s)^2 and H = -1/c (4.6)-(4.7) around the simulated plant (motor PD
    # with coupling compensation, analog): theta_t / theta_rt = 1 (4.8)
    act = dural.actuator
    g = gains_from_a(act.jm, act.nu, act.km, A)
    pd = MotorPDConfig(g.kpm, g.kvm, act.nr, act.km, 0.002, compensate_coupling=True)
    c = dural.link.stiffness
    for m in PAYLOADS:
        servo = analog_servo(single_mass_model(dural, m), pd)
        for w in np.logspace(-1, 2.5, 15):
            s = 1j * w
            re = (1 + A * s) ** 2
            tt = servo.frequency_response(s, 'theta_t')[0]
            tg = servo.frequency_response(s, 'g_coup')[0]
            closed = re * tt / (1 - re * tg / c)
            assert abs(closed - 1) < 1e-9


@pytest.mark.parametrize('c_ratio', [1 / 1.1, 1.0, 1 / 0.9])
def test_beta_0029_mu_089_is_stable_over_payloads_and_stiffness_errors(dural, c_ratio):
    for m in PAYLOADS:
        w0 = dural.omega0(m)
        assert np.max(closed_loop_poles(A, A, 0.029, 0.89, A, w0, c_ratio).real) < 0
        # with the (4.32) implementation pole delta = 1e-4 the margin shrinks: an
        # under-estimated stiffness (c_e = 0.9 c, mu c/c_e = 0.989) destabilises it
        with_delta = np.max(closed_loop_poles(A, A, 0.029, 0.89, A, w0, c_ratio, 1e-4).real)
        assert (with_delta < 0) == (c_ratio < 1.05)


def test_delta_1e_4_loses_stability_below_about_088_kg(dural):
    def worst(m):
        return np.max(closed_loop_poles(A, A, 0.029, 0.89, A, dural.omega0(m), 1.0,
                                        1e-4).real)
    assert worst(0.95) < 0 < worst(0.85)
    # without the implementation pole the same design is stable there
    assert np.max(closed_loop_poles(A, A, 0.029, 0.89, A, dural.omega0(0.85)).real) < 0


def test_routh_conditions_4_18_agree_with_the_roots(dural):
    w0 = dural.omega0(3.0)
    for beta, mu in [(0.029, 0.89), (0.035, 0.5), (0.029, 1.2), (0.025, 0.5)]:
        poly = characteristic_polynomial(A, A, beta, mu, A, w0)
        assert routh_stable(poly) == (np.max(np.roots(poly).real) < 0)
        assert all(routh_conditions(A, beta, mu, w0).values()) == routh_stable(poly)


def _trajectory_scenario(controller, payload, duration=3.0, noise=0.0, hold='exact'):
    tf, th = 1.5, np.pi
    delta = 1.2 * delta_min(9.0, th, tf)[0]
    return scenario_from_dict(dict(
        platform='duraluminium_ch4', payload=payload, model={'type': 'single_mass'},
        sample_time=0.002, duration=duration, hold=hold,
        reference=dict(type='polynomial', target=th, tf=tf, alpha=9.0, delta=delta, t0=0.1),
        controller=dict(controller, a=A, compensate_coupling=True, inner_loop='analog'),
        noise={'strain_std': noise, 'seed': 3}, sensors={'encoder': False}))


def _spread(controller, payloads):
    tips = np.array([_trajectory_scenario(controller, m).run()[0].theta_t[0]
                     for m in payloads])
    return float(np.max(tips.max(axis=0) - tips.min(axis=0)))


def test_robust_responses_differ_across_payloads_by_less_than_001_rad_pd_is_worse(dural):
    robust = _spread({'type': 'robust', 'beta': 0.029, 'mu': 0.89}, PAYLOADS)
    assert robust < 0.01
    # baselines tuned by the thesis' rule: dominant pair as close as possible to the robust
    # scheme's at the nominal 3 kg
    w0n = dural.omega0(3.0)
    target = dominant_poles(closed_loop_poles(A, A, 0.029, 0.89, A, w0n, 1.0, 1e-4))[0]
    kp, kv = tune_closest('pd', A, w0n, target)
    kpi = tune_closest('pid', A, w0n, target)
    # like the thesis, the PD is unstable at 1 kg (and here at 2 kg too); so is the PID
    assert max_real(pd_characteristic(kp, kv, A, dural.omega0(1.0))) > 0
    assert max_real(pid_characteristic(*kpi, A, dural.omega0(1.0))) > 0
    stable = [m for m in PAYLOADS if max_real(pd_characteristic(kp, kv, A, dural.omega0(m)))
              < 0]
    # the same set from python-control's closed loop of the blocks (motor loop 1/(1 + a s)^2,
    # beam w0^2/(s^2 + w0^2), PD Kpe + Kve s on the tip): not the code's polynomial
    import control
    s = control.tf('s')

    def stable_blocks(m):
        w0 = dural.omega0(m)
        loop = control.feedback(w0 ** 2 / ((1 + A * s) ** 2 * (s ** 2 + w0 ** 2)), kp + kv * s)
        return max(control.poles(loop).real) < 0
    assert stable == [m for m in PAYLOADS if stable_blocks(m)]
    assert 3.0 in stable and 1.0 not in stable      # tuned at the nominal 3 kg; 1 kg: thesis
    pd = _spread({'type': 'pid', 'kp': kp, 'kv': kv, 'tau': 1e-4}, stable)
    pid = _spread({'type': 'pid', 'kp': kpi[0], 'kv': kpi[1], 'ki': kpi[2], 'tau': 1e-4},
                  stable)
    robust_same = _spread({'type': 'robust', 'beta': 0.029, 'mu': 0.89}, stable)
    # regression guard beside the anchored bound above (robust < 0.01 rad): the baselines
    # spread several times more (4x and 7x measured; the thesis shows it only as curves,
    # Figs. 4.7-4.9)
    assert pd > 3 * robust_same
    assert pid > 3 * robust_same


def test_beta_below_a_or_mu_outside_0_1_is_refused():
    with pytest.raises(ConfigError, match=r'controller\.beta: must be >= a .*\(4\.19\)'):
        RobustConfig(a=A, beta=0.02, mu=0.5, delta=1e-4, c_e=1059.0)
    with pytest.raises(ConfigError, match=r'controller\.mu: must be in \(0, 1\)'):
        RobustConfig(a=A, beta=0.029, mu=1.5, delta=1e-4, c_e=1059.0)
    with pytest.raises(UnstableError, match=r'\(4\.19\) mu in \(0, 1\)'):
        check_robust(0.029, 1.2, A, np.array([20.0]), np.array([1.0]), [(A, A)])
    with pytest.raises(UnstableError, match=r'\(4\.33\)-\(4\.35\)'):
        check_robust(0.029, 0.95, A, np.array([20.0]), np.array([1 / 0.9]), [(A, A)])
    with pytest.raises(ConfigError, match=r'controller\.mu'):
        _trajectory_scenario({'type': 'robust', 'beta': 0.029, 'mu': 0.0}, 3.0)


def test_strain_noise_leaves_the_response_close_to_the_noise_free_one():
    ctrl = {'type': 'robust', 'beta': 0.029, 'mu': 0.89}
    clean = _trajectory_scenario(ctrl, 3.0, hold='zoh').run()[0].theta_t[0]
    noisy = _trajectory_scenario(ctrl, 3.0, noise=0.4476, hold='zoh').run()[0].theta_t[0]
    # 0.4476 N m of strain noise (std) on the c_e = 1059 N m/rad beam: 4.2e-4 rad of noise
    # on the tip estimate; the loop passes no more than its 3 sigma to the tip (6.9e-4 rad
    # max here)
    assert np.max(np.abs(noisy - clean)) < 3 * 0.4476 / 1059


def test_an_initial_tip_deflection_of_0_0872_rad_is_absorbed(dural):
    for m in (1.0, 5.0):
        sc = scenario_from_dict(dict(
            platform='duraluminium_ch4', payload=m, model={'type': 'single_mass'},
            sample_time=0.002, duration=3.0, reference={'type': 'step', 'target': 0.0},
            initial={'deflection': 0.0872}, sensors={'encoder': False},
            controller=dict(type='robust', beta=0.029, mu=0.89, a=A,
                            compensate_coupling=True, inner_loop='analog')))
        res, _ = sc.run()
        assert abs(res.theta_t[0, 0] - 0.0872) < 1e-12
        assert np.max(np.abs(res.theta_t[0, res.t > 2.5])) < 2e-3


def test_friction_from_0_to_2_nu0_stays_stable_with_beta_003_mu_099(dural):
    act = dural.actuator
    g = gains_from_a(act.jm, act.nu, act.km, A)
    for f in np.linspace(0.0, 2.0, 9):
        a1, a2 = motor_time_constants(act.jm, act.nu * f, act.km, g.kpm, g.kvm)
        assert all(nyquist_conditions(A, 0.03, 0.99, a1, a2).values())
        for m in PAYLOADS:
            poles = closed_loop_poles(a1, a2, 0.03, 0.99, A, dural.omega0(m))
            assert np.max(poles.real) < 0


def _two_mass_run(controller, m):
    tf, th = 1.5, np.pi
    sc = scenario_from_dict(dict(
        platform='duraluminium_ch4', payload=m, model={'type': 'two_mass'},
        sample_time=0.002, duration=3.0, hold='exact',
        reference=dict(type='polynomial', target=th, tf=tf, alpha=9.0,
                       delta=1.2 * delta_min(9.0, th, tf)[0], t0=0.1),
        controller=dict(controller, a=A, compensate_coupling=True, inner_loop='analog'),
        sensors={'encoder': False}))
    return sc.run()


def test_two_mass_plant_needs_the_variant_4_41_4_42():
    single = {'type': 'robust', 'beta': 0.029, 'mu': 0.89}
    variant = dict(single, two_mass=True, beta2=0.06, delta2=0.0048)
    with np.errstate(all='ignore'):
        res, _ = _two_mass_run(single, 3.0)
    assert not np.all(np.abs(res.theta_t[0]) < 10)     # diverges (section 4.6.4)
    for m in (2.0, 3.0, 5.0):
        res, metrics = _two_mass_run(variant, m)
        assert abs(metrics['steady_state_error'][0]) < 1e-3
        assert np.max(np.abs(res.theta_t[0] - res.reference[:, 0])) < 0.08


def _two_mass_max_real(mu, delta, m=3.0):
    sc = scenario_from_dict(dict(
        platform='duraluminium_ch4', payload=m, model={'type': 'two_mass'},
        sample_time=0.002, duration=1.0, reference={'type': 'step', 'target': 0.0},
        controller=dict(type='robust', beta=0.029, mu=mu, delta=delta, a=A,
                        compensate_coupling=True, inner_loop='analog')))
    plant = sc.build_plant()
    ctrl = sc.build_controller(plant)
    servo = analog_servo(plant, ctrl.inner.config, ctrl.outer)
    return float(np.max(np.linalg.eigvals(servo.a).real)), plant


def test_the_single_mass_design_on_the_two_mass_plant_is_stable_only_below_mu_7_16(dural):
    # p. 104: "unstable unless we select mu < 7/16".  Beam theory: with both masses held,
    # rotating the root of a cantilever loaded at l/2 and l (static condensation of the two
    # lumped masses) takes a root torque 16/7 of the single-mass c = 3EI/l, and the
    # high-frequency loop gain of (4.32) tends to mu times that ratio as delta -> 0
    _, plant = _two_mass_max_real(0.3, 1e-7)
    root = plant.c[plant.output_names.index('g_coup'), plant.state_names.index('theta_m')]
    np.testing.assert_allclose(root / dural.link.stiffness, 16 / 7, rtol=1e-9)
    # the closed loop: a finite delta lowers the bound (the loop's high-frequency gain rolls
    # off only above 1/delta, past the second mode), so the bound grows towards 7/16 as delta
    # shrinks; at delta = 1e-7 s it is within 5 % below it (measured 2.5 %), never above
    assert _two_mass_max_real(0.95 * 7 / 16, 1e-7)[0] < 0
    assert _two_mass_max_real(1.01 * 7 / 16, 1e-7)[0] > 0
    assert _two_mass_max_real(0.95 * 7 / 16, 1e-6)[0] > 0


def test_the_two_mass_feedback_block_is_k_times_4_41_at_every_frequency():
    # (4.41): theta_rm / G_coup = k (1 + beta' s)^2 / (1 + delta' s)^3, k = mu a^2 / (beta'^2 c_e)
    # (4.11); evaluated from the formula, against the state-space block the controller runs
    cfg = RobustConfig(a=A, beta=0.029, mu=0.89, delta=1e-4, c_e=1059.0, two_mass=True,
                       beta2=0.06, delta2=0.0048)
    s = 1j * np.logspace(-1, 4, 50)
    k = 0.89 * A ** 2 / (0.06 ** 2 * 1059.0)
    np.testing.assert_allclose(cfg.outer().frequency_response(s, 1),
                               k * (1 + 0.06 * s) ** 2 / (1 + 0.0048 * s) ** 3, rtol=1e-9)


def _digital(platform, m, duration=0.1, deflection=0.0, **ctrl):
    sc = scenario_from_dict(dict(platform=platform, km='thesis', payload=m,
                                 model={'type': 'single_mass'}, sample_time=0.002,
                                 duration=duration, reference={'type': 'step', 'target': 0.0},
                                 initial={'deflection': deflection},
                                 controller=dict(ctrl, type='robust',
                                                 compensate_coupling=True)))
    plant = sc.build_plant()
    return sc, plant, sc.build_controller(plant)


def _envelope_rate(x, first, last, w=50):
    """ln of the envelope growth per sample between windows ``first`` and ``last``."""
    env = [np.abs(x[i * w:(i + 1) * w]).max() for i in (first, last)]
    return math.log(env[1] / env[0]) / ((last - first) * w), env


def test_digital_loop_stability_predicts_the_simulated_divergence_and_decay():
    from flexarm_core.simulation import digital_spectral_radius
    # released from a deflection, a loop's free response grows or decays at the rate of
    # its dominant pole: |x| ~ rho^k (the envelope of a sum of modes: the second mode's
    # beating makes the fitted rate a few % off, the tolerances below)
    # the chapter 4 design cannot run digitally at 2 ms: stable only for delta << 5e-4 s
    sc, plant, ctrl = _digital('duraluminium_ch4', 3.0, 0.6, 1e-6, a=A, beta=0.029, mu=0.89)
    rho = digital_spectral_radius(plant, ctrl)
    assert rho > 1
    res, _ = sc.run()
    x = res.theta_t[0]
    assert np.abs(res.command[0, :300]).max() < 6.0          # linear: not saturated yet
    rate, env = _envelope_rate(x, 1, 5)
    assert env[1] > 50 * env[0]                              # it diverges ...
    assert rate == pytest.approx(math.log(rho), rel=0.15)    # ... at its pole's rate
    # a design for the 2 ms loop on the carbon rig: beta > a + delta leaves a margin
    sc, plant, ctrl = _digital('carbon_fibre', 0.06082, 3.0, 1e-2, a=0.02, beta=0.03,
                               mu=0.85, delta=0.006)
    rho = digital_spectral_radius(plant, ctrl)
    assert rho < 1
    res, _ = sc.run()
    rate, env = _envelope_rate(res.theta_t[0], 4, 29)
    assert env[1] < 0.75 * env[0]                            # it decays ...
    assert rate == pytest.approx(math.log(rho), rel=0.2)     # ... at its pole's rate


def test_cli_robust_design_prints_beta_mu_and_margins(capsys):
    import json
    from flexarm_ros.cli import main
    assert main(['robust', 'design', '--platform', 'duraluminium_ch4', '--payload-range',
                 '1', '5', '--c-error', '0.1', '--nu-range', '0', '2', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['beta'] >= A and 0 < out['mu'] < 1
    assert out['mu'] / 0.9 < 1 and out['worst_real_part'] < 0


def test_the_split_reference_part_differs_from_the_filtered_one_by_the_2_delta_delay():
    # split (Fig. 4.16): (1 + beta s)^2 theta_rt from the analytic derivatives, without the
    # implementation filter 1/(1 + delta s)^2 that the unsplit Re applies to the reference.
    # To first order in delta that filter is a delay of 2 delta, so the tips differ by
    # 2 delta max |d/dt (1 + beta s)^2 theta_rt| (the loop passes the reference with unit
    # gain); the first-order error is of the order delta/beta = 0.3 %
    ctrl = {'type': 'robust', 'beta': 0.029, 'mu': 0.89, 'delta': 1e-4}
    tips = {s: _trajectory_scenario(dict(ctrl, split=s), 3.0).run()[0].theta_t[0]
            for s in (True, False)}
    ref = _trajectory_scenario(dict(ctrl, split=True), 3.0).build_reference()
    d = ref.derivatives(np.linspace(0.0, 3.0, 30001))
    rate = d[:, 1] + 2 * 0.029 * d[:, 2] + 0.029 ** 2 * d[:, 3]
    expected = 2 * 1e-4 * np.max(np.abs(rate))
    assert np.max(np.abs(tips[True] - tips[False])) == pytest.approx(expected, rel=0.02)
