"""Identification of an arm from a recorded experiment (issue 16).

Every expected value is the simulated plant's own constant (its platform file, the
scenario's damping, the gauge constant the plant's sensor applies); a value passes when it
lies within four of its reported standard errors (a Gaussian estimate leaves that band with
probability 6e-5; the simulations are seeded, so the outcome is deterministic).
"""

import json
import math
from pathlib import Path
import re

import numpy as np
import pytest
import yaml

from flexarm_core import identification
from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.identification import (experiment, ExperimentData, hac_regression,
                                         IdentificationReference, identify, predicted_peaks)
from flexarm_core.platforms import load_platform
from flexarm_core.scenario import load_scenario
from flexarm_ros.cli import main as flexarm

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'identify_carbon.yaml')
XI = 0.0458         # 1/s: the scenario's beam damping (Table 2.6's xi)
SETTINGS = {        # the experiment per platform: the scenario, or overrides a slower or
    'carbon_fibre': [],                             # heavier arm needs
    'glass_fibre': ['platform=glass_fibre', 'reference.amplitude=0.04', 'reference.rest=4',
                    'reference.moves=6', 'duration=28'],
    'duraluminium': ['platform=duraluminium', 'reference.amplitude=0.05',
                     'reference.move_times=[0.4, 0.8, 1.2]', 'duration=32'],
    'duraluminium_ch4': ['platform=duraluminium_ch4', 'reference.amplitude=0.04',
                         'reference.move_times=[0.6, 1.2, 1.8]', 'duration=34'],
}


def _truth(sc):
    p = sc.platform
    a = p.actuator
    w0 = math.sqrt(p.link.stiffness / (sc.payload * p.link.length ** 2))     # (2.41)
    return {'natural_frequency': w0, 'damping_ratio': XI / (2.0 * w0), 'damping': XI,
            'stiffness': 3.0 * p.link.youngs_modulus * p.link.iz / p.link.length,  # (2.38)
            'payload': sc.payload, 'jm': a.jm, 'nu': a.nu, 'km': a.km, 'coulomb': a.coulomb,
            'gauge_gain': sc.sensors().gauge.gain}


def _bag(tmp_path, overrides, name='bag'):
    out = tmp_path / name
    args = ['simulate', SCENARIO, '--bag', str(out)]
    for o in overrides:
        args += ['--set', o]
    assert flexarm(args) == 0
    return out


def _identify(capsys, bag, *extra, beam='massless'):
    # the simulated plants of these bags are single-mass (2.41): their beam has no mass
    capsys.readouterr()
    assert flexarm(['identify', str(bag), '--json', '--beam', beam, *extra]) == 0
    return json.loads(capsys.readouterr().out)


def _assert_within(found, truth, sigmas=4.0):
    for key, true in truth.items():
        est = found[key]
        if est.get('given'):
            assert est['value'] == pytest.approx(true, rel=1e-12), key
            continue
        assert abs(est['value'] - true) <= sigmas * est['std'], (
            f"{key}: {est['value']:.6g} +- {est['std']:.3g}, true {true:.6g}")


@pytest.mark.parametrize('platform', sorted(SETTINGS))
def test_every_platform_is_identified_from_a_simulated_bag_within_four_standard_errors(
        platform, tmp_path, capsys):
    overrides = ['noise.strain_variance=1e-5'] + SETTINGS[platform]   # the thesis' gauge noise
    sc = load_scenario(SCENARIO, overrides)
    assert sc.platform.name == platform
    bag = _bag(tmp_path, overrides)
    truth = _truth(sc)
    by_km = _identify(capsys, bag, '--out', str(tmp_path / 'mine.yaml'))
    assert by_km['anchor'] == 'km' and by_km['km']['given']
    _assert_within(by_km, truth)
    # weighed payload as the anchor instead: km is then identified
    by_mass = _identify(capsys, bag, '--payload', str(sc.payload))
    assert by_mass['anchor'] == 'payload' and not by_mass['km'].get('given')
    _assert_within(by_mass, truth)
    # a real fit, not a loose one: the frequency to 0.5 %, the payload and jm to 3 %
    assert by_km['natural_frequency']['std'] < 5e-3 * truth['natural_frequency']
    assert by_km['payload']['std'] < 0.03 * truth['payload']
    assert by_km['jm']['std'] < 0.03 * truth['jm']
    assert all(f['fit_percent'] > 90.0 for f in by_km['fit'].values())
    # the written platform loads everywhere a platform file is accepted and carries the values
    mine = load_platform(tmp_path / 'mine.yaml')
    assert mine.payload.nominal == pytest.approx(by_km['payload']['value'], rel=1e-12)
    assert mine.link.stiffness == pytest.approx(by_km['stiffness']['value'], rel=1e-9)
    assert mine.actuator.jm == pytest.approx(by_km['jm']['value'], rel=1e-12)
    again = load_scenario(SCENARIO, overrides + [f'platform={tmp_path / "mine.yaml"}'])
    assert again.sensors().gauge.gain == pytest.approx(by_km['gauge_gain']['value'], rel=1e-9)


def test_coulomb_friction_is_identified_when_the_rig_has_it(tmp_path, capsys):
    data = yaml.safe_load((ROOT / 'config' / 'platforms' / 'carbon_fibre.yaml').read_text())
    data['name'] = 'carbon_with_friction'
    data['actuator']['coulomb'] = 2.0e-3           # N m, motor side: 0.1 N m at the link
    plat = tmp_path / 'carbon_with_friction.yaml'
    plat.write_text(yaml.safe_dump(data))
    overrides = [f'platform={plat}']
    sc = load_scenario(SCENARIO, overrides)
    found = _identify(capsys, _bag(tmp_path, overrides))
    _assert_within(found, _truth(sc))
    assert found['coulomb']['std'] < 0.1 * 2.0e-3
    assert not any(w.startswith('coulomb') for w in found['warnings'])


def test_the_chapter_5_design_from_the_identified_file_matches_the_true_one(tmp_path, capsys):
    from flexarm_core.control.adaptive import design_pd
    from flexarm_core.control.motor import gains_from_a
    bag = _bag(tmp_path, [])
    _identify(capsys, bag, '--out', str(tmp_path / 'mine.yaml'))
    true, mine = load_platform('carbon_fibre'), load_platform(tmp_path / 'mine.yaml')
    a = 0.02                                         # s, the chapter 5 inner loop
    for p in (true, mine):
        assert p.actuator.nr == 50
    g_true = gains_from_a(true.actuator.jm, true.actuator.nu, true.actuator.km, a)   # (3.4)
    g_mine = gains_from_a(mine.actuator.jm, mine.actuator.nu, mine.actuator.km, a)
    assert g_mine.kpm == pytest.approx(g_true.kpm, rel=0.01)
    assert g_mine.kvm == pytest.approx(g_true.kvm, rel=0.01)
    m = true.payload.nominal
    outer_true = design_pd(a, true.omega0(m))       # Table 5.6's rule, Mp = 0, ts = 1 s
    outer_mine = design_pd(a, mine.omega0(mine.payload.nominal))
    np.testing.assert_allclose(outer_mine, outer_true, rtol=0.01)
    # README step 6 as written: a shipped scenario on the file, at the identified payload
    # (payload=nominal), its `km: thesis` controllers reading the base's Table 2.3 km 0.226
    assert mine.actuator.km_thesis == true.actuator.km_thesis == 0.226
    from flexarm_core.scenario import load_scenario
    sc = load_scenario('adaptive_carbon', [f'platform={tmp_path / "mine.yaml"}',
                                           'payload=nominal'])
    assert sc.payload == mine.payload.nominal == pytest.approx(m, rel=0.01)


def test_a_bag_with_too_little_excitation_gets_warnings_not_confident_numbers(
        tmp_path, capsys):
    # moves of 0.5 mrad (seven encoder counts): every value more than four standard errors
    # off the truth must be named in a warning
    overrides = ['reference.amplitude=0.0005']
    sc = load_scenario(SCENARIO, overrides)
    found = _identify(capsys, _bag(tmp_path, overrides))
    assert found['warnings']
    text = ' '.join(found['warnings'])
    truth = _truth(sc)
    wrong = [k for k, v in truth.items() if not found[k].get('given')
             and abs(found[k]['value'] - v) > 4.0 * found[k]['std']]
    assert wrong, 'the test needs a record that misleads the fit'
    assert all(k in text for k in wrong), (wrong, found['warnings'])
    # the short chapter 5 manoeuvre (4 s, the vibration controlled away): flagged likewise
    bag = tmp_path / 'ch5'
    assert flexarm(['simulate', str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml'),
                    '--bag', str(bag)]) == 0
    found = _identify(capsys, bag)
    sc = load_scenario(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')
    truth = _truth(sc)
    truth['damping'], truth['damping_ratio'] = 0.0, 0.0          # that model is undamped
    text = ' '.join(found['warnings'])
    wrong = [k for k, v in truth.items() if not found[k].get('given')
             and abs(found[k]['value'] - v) > 4.0 * found[k]['std']]
    assert all(k in text for k in wrong), (wrong, found['warnings'])


def test_no_platform_file_is_written_from_a_fit_with_non_physical_values(tmp_path, capsys):
    # the command sign flipped in the bag (a miswired amplifier): the motor equation makes
    # the inertia negative; identify says so and writes nothing
    from rosbags.rosbag2 import Reader, Writer
    from rosbags.typesys import get_typestore, Stores
    src = _bag(tmp_path, [], name='src')
    ts = get_typestore(Stores.ROS2_JAZZY)
    flipped = tmp_path / 'flipped'
    with Reader(src) as r, Writer(flipped, version=9) as w:
        conns = {c.id: w.add_connection(c.topic, c.msgtype, typestore=ts) for c in r.connections}
        for c, stamp, raw in r.messages():
            if c.topic.endswith('motor_command/applied'):
                msg = ts.deserialize_cdr(raw, c.msgtype)
                msg.data = -msg.data
                raw = ts.serialize_cdr(msg, c.msgtype)
            elif c.topic.endswith('motor_command/applied_stamped'):
                msg = ts.deserialize_cdr(raw, c.msgtype)
                msg.effort = -msg.effort
                raw = ts.serialize_cdr(msg, c.msgtype)
            w.write(conns[c.id], stamp, raw)
    out = tmp_path / 'never.yaml'
    capsys.readouterr()
    assert flexarm(['identify', str(flipped), '--platform', 'carbon_fibre', '--out',
                    str(out)]) == 2
    err = capsys.readouterr().err
    assert 'non-positive' in err and 'no platform file written' in err and not out.exists()


def _rewrite(src, dst, late=None, drop=()):
    # copy a bag; the unstamped applied commands ``late`` (a boolean per message) received
    # 1.5 samples later, the topics ending as in ``drop`` left out
    from rosbags.rosbag2 import Reader, Writer
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(src) as r, Writer(dst, version=9) as w:
        meta = yaml.safe_load((src / 'metadata.yaml').read_text())
        for k, v in (meta['rosbag2_bagfile_information'].get('custom_data') or {}).items():
            w.set_custom_data(k, v)
        conns = {c.id: w.add_connection(c.topic, c.msgtype, typestore=ts)
                 for c in r.connections if not c.topic.endswith(drop)}
        i = 0
        for c, stamp, raw in r.messages():
            if c.id not in conns:
                continue
            if c.topic.endswith('motor_command/applied') and late is not None:
                stamp += int(3e6) if late[i] else 0        # 1.5 T = 3 ms after
                i += 1
            w.write(conns[c.id], stamp, raw)


def test_a_command_that_reached_the_arm_late_is_placed_by_its_stamp_not_by_the_bag_time(
        tmp_path, capsys):
    # what a loaded realtime loop records: the commands as sent reach the recorder late
    # (here 40 % of them, 1.5 samples); the rig's stamped report of what drove it does not
    # move, so the fit is the one of the undisturbed record, value for value
    src = _bag(tmp_path, [], name='src')
    base = _identify(capsys, src)
    n = int(round(load_scenario(SCENARIO).duration / 0.002)) + 1
    late = np.random.default_rng(3).random(n) < 0.4
    _rewrite(src, tmp_path / 'late', late)
    found = _identify(capsys, tmp_path / 'late')
    for key in ('natural_frequency', 'payload', 'stiffness', 'jm', 'nu', 'km', 'coulomb'):
        assert found[key]['value'] == pytest.approx(base[key]['value'], rel=1e-12), key
    assert found['warnings'] == base['warnings']
    # the same record without the stamped topic (a bag of an older recorder): the commands
    # are placed by bag time, a note says how, and the misplaced ones move the fit
    _rewrite(src, tmp_path / 'unstamped', late, drop=('applied_stamped',))
    old = _identify(capsys, tmp_path / 'unstamped')
    assert any('no motor_command/applied_stamped' in w for w in old['warnings'])
    assert old['jm']['value'] != pytest.approx(base['jm']['value'], rel=1e-3)


def test_a_record_without_motor_moves_is_refused_naming_what_is_missing(tmp_path, capsys):
    bag = _bag(tmp_path, ['reference={type: step, target: 0.0}', 'duration=6'])
    capsys.readouterr()
    assert flexarm(['identify', str(bag)]) == 2
    err = capsys.readouterr().err
    assert 'identification motor fit: the motor did not move' in err, err
    assert 'Nyquist' not in err                    # not an option the user never set


def test_a_bag_missing_a_topic_is_refused_naming_it(tmp_path, capsys):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import get_typestore, Stores
    bag = tmp_path / 'empty'
    with Writer(bag, version=9) as w:
        w.add_connection('/flexarm/joint_states', 'sensor_msgs/msg/JointState',
                         typestore=get_typestore(Stores.ROS2_JAZZY))
    capsys.readouterr()
    assert flexarm(['identify', str(bag), '--platform', 'carbon_fibre']) == 2
    assert 'strain_gauge/raw' in capsys.readouterr().err
    # a record without any applied command (neither topic) names the stamped one
    _rewrite(_bag(tmp_path, [], name='src'), tmp_path / 'no_command',
             drop=('motor_command/applied', 'motor_command/applied_stamped'))
    capsys.readouterr()
    assert flexarm(['identify', str(tmp_path / 'no_command')]) == 2
    assert 'no applied command' in capsys.readouterr().err


def test_simulate_bag_is_read_back_by_analyze_to_the_same_metrics(tmp_path, capsys):
    from flexarm_ros.cli.bag import analyze
    sc_path = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')
    bag = tmp_path / 'robust'
    capsys.readouterr()
    assert flexarm(['simulate', sc_path, '--json', '--bag', str(bag)]) == 0
    sim = json.loads(capsys.readouterr().out)
    out, missing = analyze(bag)
    assert missing == ['payload']          # offline, no payload estimator publishes
    n = int(round(sim['duration'] / sim['sample_time'])) + 1
    for topic in ('joint_states', 'strain_gauge/raw', 'ground_truth/joint_states', 'reference',
                  'motor_command/applied', 'coupling_torque', 'tip/joint_states'):
        assert out['counts'][topic] == n
    for key in ('overshoot', 'steady_state_error', 'residual_vibration', 'max_tracking_error',
                'peak_voltage', 'energy'):
        assert out[key] == pytest.approx(sim[key], rel=1e-9, abs=1e-12), key
    assert out['settling_time'] == pytest.approx(sim['settling_time'], abs=1e-6)
    # a bag is never overwritten
    assert flexarm(['simulate', sc_path, '--bag', str(bag)]) == 2
    assert 'exists' in capsys.readouterr().err


def test_the_experiment_stays_inside_the_platform_limits_or_names_the_bound():
    sc = load_scenario(SCENARIO)
    ref = sc.build_reference()
    peaks = predicted_peaks(ref, sc.platform, sc.payload)
    assert peaks['voltage'] <= 0.8 * sc.platform.actuator.v_max
    assert peaks['deflection'] <= 0.5 * sc.platform.limits.deflection
    res, _ = sc.run()              # and the simulated run keeps them (the loop's lag included)
    assert np.max(np.abs(res.command)) <= 0.8 * sc.platform.actuator.v_max
    defl = res.outputs['theta_m'][0] - res.outputs['theta_t'][0]
    assert np.max(np.abs(defl)) <= 0.5 * sc.platform.limits.deflection
    with pytest.raises(InfeasibleError, match='identification deflection.*reference.amplitude'):
        load_scenario(SCENARIO, ['reference.amplitude=0.1'])
    with pytest.raises(InfeasibleError, match='identification voltage.*v_max'):
        load_scenario(SCENARIO, ['platform=duraluminium'])
    with pytest.raises(ConfigError, match='reference.moves'):
        load_scenario(SCENARIO, ['reference.moves=1'])
    with pytest.raises(ConfigError, match=r'reference.move_times\[1\]'):
        load_scenario(SCENARIO, ['reference.move_times=[0.2, -1]'])


def test_a_shifted_experiment_is_checked_as_the_one_at_the_origin_without_planning_again():
    # the trajectory server's ~/identify starts the experiment where the arm holds, when it
    # is asked, and a controller's parameter change rebuilds the scenario's; both run in a
    # loop's thread, where the stiffness band's check (0.4 s, 200 samples) would stall it.
    # The beam sees the motor's acceleration and the voltage its velocity and acceleration:
    # neither depends on where or when the moves start, so the peaks of a shifted
    # experiment are those at the origin (to the integrator's rounding, 1e-9), and the
    # check done at the scenario's load serves every later start
    import dataclasses
    sc = load_scenario(SCENARIO)
    ref = sc.build_reference()
    here = predicted_peaks(ref, sc.platform, sc.payload)
    there = predicted_peaks(dataclasses.replace(ref, start=0.31, t0=47.123), sc.platform,
                            sc.payload)
    for key in ('deflection', 'voltage', 'deflection_nominal', 'stiffness_factor'):
        assert there[key] == pytest.approx(here[key], rel=1e-9), key
    cfg = dict(sc.data['reference'], start=-0.2, t0=12.345)
    before = experiment._check_feasible_once.cache_info()
    moved = identification.identification_reference(cfg, sc, sc.source)
    after = experiment._check_feasible_once.cache_info()
    assert (moved.start, moved.t0) == (-0.2, 12.345)
    assert after.misses == before.misses and after.hits == before.hits + 1
    # a refusal is not kept: an infeasible experiment is refused wherever it starts
    bad = dict(cfg, amplitude=0.1)
    for start in (0.0, 0.7):
        with pytest.raises(InfeasibleError, match='identification deflection'):
            identification.identification_reference(dict(bad, start=start), sc, sc.source)


def _brute_deflection(ref, alpha, beta=0.0, gamma=0.0):
    """Peak |delta| of delta'' + (alpha d + beta d^3) / cos^2(gamma d) = theta_r'', solve_ivp."""
    from scipy.integrate import solve_ivp

    def f(t, x):
        acc = ref.derivatives(np.array([t]))[0, 2]
        return [x[1], acc - (alpha * x[0] + beta * x[0] ** 3) / np.cos(gamma * x[0]) ** 2]
    t = np.arange(ref.t0, ref.duration, 1e-3)
    sol = solve_ivp(f, (t[0], t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12,
                    max_step=0.01, method='DOP853')
    return float(np.max(np.abs(sol.y[0])))


def test_the_experiment_is_planned_for_the_worst_stiffness_within_20_percent(monkeypatch):
    # the arm is not identified yet: its stiffness may be 20 % off the base platform's, and
    # the undamped ringing of the moves adds with a phase set by the stiffness.  The planned
    # peak is the worst over the band, checked against an independent integration (scipy's
    # DOP853 at 1e-10) at the planned worst and at the band's ends
    ref = IdentificationReference(amplitude=0.065, moves=12)
    p = load_platform('carbon_fibre')
    m = p.payload.nominal
    peaks = predicted_peaks(ref, p, m)
    w2 = p.link.stiffness / (m * p.link.length ** 2)
    f = peaks['stiffness_factor']
    assert 0.8 <= f <= 1.2
    np.testing.assert_allclose(peaks['deflection'], _brute_deflection(ref, w2 * f), rtol=1e-3)
    for edge in (0.8, 1.2, 1.0):
        assert _brute_deflection(ref, w2 * edge) <= peaks['deflection'] * (1 + 1e-3)
    np.testing.assert_allclose(peaks['deflection_nominal'], _brute_deflection(ref, w2),
                               rtol=1e-3)
    # the band's 161 points find its worst: ten times denser moves it by under 0.5 %
    monkeypatch.setattr(experiment, 'BAND_POINTS', 1601)
    dense = predicted_peaks(ref, p, m)
    assert (1 - 1e-9) * peaks['deflection'] <= dense['deflection'] <= 1.005 * peaks['deflection']
    # a stiffness 20 % off moves the planned peak far from the nominal one (the reason for
    # the band): here by more than 20 %
    assert peaks['deflection'] > 1.2 * peaks['deflection_nominal']
    # the amplitude the nominal check alone let through (0.08: 0.209 rad nominal) is refused,
    # naming the band
    with pytest.raises(InfeasibleError, match=r'identification deflection.*0\.8-1\.2 x'):
        load_scenario(SCENARIO, ['reference.amplitude=0.08'])


def test_a_nonlinear_arm_is_planned_with_its_own_large_deflection_law():
    # the glass arm's (2.67) (Table 2.6) stiffens with the deflection; planned with it, the
    # peak is the integrated law's (DOP853), and the simulated experiment on the nonlinear
    # plant stays under it; the linear prediction would have planned far less
    from flexarm_core.models.nonlinear import nonlinear_model
    p = load_platform('glass_fibre')
    m = p.payload.nominal
    ref = IdentificationReference(amplitude=0.04, moves=6, rest=1.5)
    nl_peaks = predicted_peaks(ref, p, m, model='nonlinear', stiffness_error=0.0)
    lin = predicted_peaks(ref, p, m, stiffness_error=0.0)
    nl = nonlinear_model(p, m)
    np.testing.assert_allclose(nl_peaks['deflection'],
                               _brute_deflection(ref, nl.alpha, nl.beta, nl.gamma), rtol=1e-3)
    assert nl_peaks['deflection'] > 1.5 * lin['deflection']
    sc = load_scenario(SCENARIO, ['platform=glass_fibre', 'model={type: nonlinear}',
                                  'reference.amplitude=0.04', 'reference.moves=6',
                                  'duration=12'])
    res, _ = sc.run()
    defl = np.max(np.abs(res.outputs['theta_m'][0] - res.outputs['theta_t'][0]))
    band = predicted_peaks(sc.build_reference(), p, m, model='nonlinear')
    assert defl <= band['deflection']
    assert defl > lin['deflection']


def test_the_experiment_reference_is_smooth_and_its_derivatives_are_consistent():
    ref = IdentificationReference(amplitude=0.1, moves=6, move_times=(0.2, 0.5), rest=1.0)
    dt = 2e-5
    t = np.arange(0.0, ref.duration, dt)
    d = ref.derivatives(t)
    # each column is the time derivative of the one before: central differences, whose error
    # is O(dt^2) where the column is smooth and O(dt / tau) at a move's ends, where the snap
    # has a kink (C4, not C5): below 1e-3 of the column's peak at dt = 2e-5 s
    for k in range(4):
        num = np.gradient(d[:, k], dt)
        scale = np.max(np.abs(d[:, k + 1]))
        assert np.max(np.abs(num[1:-1] - d[1:-1, k + 1])) < 1e-3 * scale, k
    assert d[0, 0] == 0.0 and d[-1, 0] == pytest.approx(0.0, abs=1e-12)
    assert np.max(np.abs(d[:, 0])) <= 0.1 + 1e-12
    levels = np.asarray(ref.levels)
    assert np.all(np.abs(np.diff(levels[:-1])) >= 0.05 - 1e-12)   # moves of half the amplitude
    rests = [(s + tau, s + tau + ref.rest) for s, tau in
             zip(ref.starts, [ref.move_times[i % 2] for i in range(6)])]
    for lo, hi in rests:                                           # still during the rests
        inside = (t > lo + dt) & (t < hi - dt)
        assert np.all(d[inside, 1:] == 0.0)


def test_hac_standard_errors_match_the_analytic_variance_under_autocorrelation():
    # y = b x + e with x and e independent AR(1) (coefficients phi, rho): the OLS slope has
    # variance sigma_e^2 / (N sigma_x^2) (1 + phi rho) / (1 - phi rho) for large N
    rng = np.random.default_rng(5)
    n, phi, rho, reps = 4000, 0.9, 0.8, 200

    def ar1(c, size):
        w = rng.standard_normal((size, n))
        out = np.empty_like(w)
        out[:, 0] = w[:, 0] / math.sqrt(1 - c * c)
        for k in range(1, n):
            out[:, k] = c * out[:, k - 1] + w[:, k]
        return out * math.sqrt(1 - c * c)          # unit variance
    xs, es = ar1(phi, reps), ar1(rho, reps)
    true_var = (1 + phi * rho) / (1 - phi * rho) / n
    slopes, variances = [], []
    for x, e in zip(xs, es):
        b, cov, _ = hac_regression(x[:, None], 2.0 * x + e, lags=60)
        slopes.append(b[0])
        variances.append(cov[0, 0])
    # the Monte Carlo variance of 200 slopes is within 20 % of the analytic one (its own
    # relative standard error is sqrt(2/200) = 10 %); the mean HAC variance within 25 %
    # (Bartlett's window is biased low by about the autocorrelation mass beyond the lag)
    assert np.var(slopes) == pytest.approx(true_var, rel=0.2)
    assert np.mean(variances) == pytest.approx(true_var, rel=0.25)
    assert np.mean(slopes) == pytest.approx(2.0, abs=4 * math.sqrt(true_var / reps))


def test_bad_experiment_data_is_refused_naming_the_field():
    t = np.arange(1000) * 0.002
    ok = np.zeros(1000)
    bad = ok.copy()
    bad[10] = np.nan
    with pytest.raises(ConfigError, match='gauge: 1 non-finite'):
        ExperimentData(t, ok, bad, ok)
    with pytest.raises(ConfigError, match='command: has 999 samples'):
        ExperimentData(t, ok, ok, ok[:-1])
    jitter = t.copy()
    jitter[500:] += 0.001
    with pytest.raises(ConfigError, match='t: samples must be uniform'):
        ExperimentData(jitter, ok, ok, ok)
    data = ExperimentData(t, ok, ok, ok)
    with pytest.raises(ConfigError, match='damping_mode'):
        identify(data, load_platform('carbon_fibre'), damping_mode='viscous')


def test_reported_standard_errors_are_never_below_the_spread_of_repeated_noisy_fits():
    # 16 runs of the experiment, the thesis' gauge noise drawn anew for each (one batch):
    # the spread of the 16 estimates is the noise's share of their error, known to 18 %
    # (the sample std of 16 values: relative standard error 1/sqrt(2 x 15)).  A reported
    # standard error may be larger (the HAC residual also carries what the noise does not
    # vary: encoder quantisation, the model's mismatch, the same in every run), never
    # smaller beyond that sampling error: bound 0.6 (2.2 sampling errors).  Measured: 1.0
    # (gauge_per_rad) to 5.4 (coulomb) times the spread; w0 2.2 times, so its upper bound
    # 3.5 still tells a doubled standard error (4.4) apart.  These are the HAC (type A)
    # standard errors (replays=0): the method's own error has its test below
    n = 16
    sc = load_scenario(SCENARIO, ['noise.strain_variance=1e-5', f'batch={n}'])
    res, _ = sc.run()
    cal = sc.sensors().calibration
    found = {}
    for b in range(n):
        data = ExperimentData(res.t, res.measured_theta_m[b],
                              res.measured_g_coup[b] * cal.gain + cal.offset, res.command[b])
        for key, est in identify(data, sc.platform, beam='massless',
                                 replays=0).values.items():
            if not est.given:
                found.setdefault(key, []).append((est.value, est.std))
    ratios = {}
    for key, pairs in found.items():
        v = np.array(pairs)
        ratios[key] = float(np.mean(v[:, 1]) / np.std(v[:, 0], ddof=1))
    assert len(ratios) >= 8
    assert all(r >= 0.6 for r in ratios.values()), ratios
    assert 0.6 <= ratios['natural_frequency'] <= 3.5, ratios


def _late_record(tmp_path, delay):
    # a record whose commands reached the arm ``delay`` samples after the sample they are
    # stamped with: the bag holds at sample k what the plant applied at k + delay (the
    # request as the amplifier clipped it)
    import dataclasses
    from flexarm_ros.bag.sim import write_bag
    sc = load_scenario(SCENARIO, [f'command_delay={delay}'])
    run, _ = sc.run()
    ahead = np.concatenate([run.command[:, delay:],
                            np.repeat(run.command[:, -1:], delay, axis=1)], axis=1)
    asked = dataclasses.replace(run, command=ahead)
    bag = tmp_path / f'late{delay}'
    write_bag(asked, sc, bag, overrides=[f'command_delay={delay}'])
    return bag


@pytest.mark.parametrize('true_delay', [12, 10])
def test_a_delay_past_max_delay_is_warned_and_writes_no_file_but_one_at_it_is_found(
        true_delay, tmp_path, capsys):
    # the search goes up to 10 samples.  Past it (12) the fit still improves at 11: warned,
    # flagged, no platform file (pinned at 10, nu comes out 79 % low); at it (10)
    # the fit is best at 10 and worse at 11: found, nothing said, the file written
    bag = _late_record(tmp_path, true_delay)
    res = _identify(capsys, bag, '--max-delay', '10')
    said = [w for w in res['warnings'] if 'longer than max_delay (10 samples)' in w]
    out = tmp_path / 'arm.yaml'
    code = flexarm(['identify', str(bag), '--max-delay', '10', '--out', str(out)])
    err = capsys.readouterr().err
    motor = res['fit']['motor']
    if true_delay > 10:
        assert motor['delay'] == 10 and motor['delay_beyond_limit'] and said
        assert code == 2 and not out.exists()
        assert 'error: --max-delay: the command delay is longer than 10 samples' in err
        again = _identify(capsys, bag, '--max-delay', '14')
        assert again['fit']['motor']['delay'] == true_delay
        assert not again['fit']['motor']['delay_beyond_limit']
        assert not any('longer than max_delay' in w for w in again['warnings'])
    else:
        assert motor['delay'] == 10 and not motor['delay_beyond_limit'] and not said
        assert code == 0 and out.exists()


def test_the_out_file_and_max_delay_are_checked_before_the_bag_is_read(tmp_path, capsys):
    missing = tmp_path / 'no_bag'                 # never read: each refusal comes first
    there = tmp_path / 'there.yaml'
    there.write_text('keep me\n')
    for extra, said in ((['--out', str(tmp_path / 'nodir' / 'a.yaml')],
                         f'--out: directory {tmp_path / "nodir"} does not exist'),
                        (['--out', str(there)], f'--out: {there} exists (give --force'),
                        (['--out', str(tmp_path / 'a.txt')],
                         "--out: a platform file ends in .yaml, got 'a.txt'")):
        capsys.readouterr()
        assert flexarm(['identify', str(missing), *extra]) == 2
        err = capsys.readouterr().err
        assert f'flexarm identify: error: {said}' in err, err
    assert there.read_text() == 'keep me\n'
    # the search is bounded by the watchdog's 0.5 s: 250 samples at 2 ms
    bag = _bag(tmp_path, ['duration=8'])
    capsys.readouterr()
    assert flexarm(['identify', str(bag), '--max-delay', '100000']) == 2
    assert 'max_delay: must be an integer in [0, 250] samples' in capsys.readouterr().err


def test_coulomb_friction_goes_into_the_file_only_above_three_standard_errors():
    # the rule, at points either side of it: a frictionless arm's estimate is N(0, std), so
    # at 3 standard errors 0.27 % of such records would still write friction (2: 4.6 %)
    from flexarm_core.identification import Estimate, identified_platform
    sc = load_scenario(SCENARIO)
    run, _ = sc.run()
    cal = sc.sensors().calibration
    res = identify(ExperimentData(run.t, run.measured_theta_m[0],
                                  run.measured_g_coup[0] * cal.gain + cal.offset,
                                  run.command[0]), sc.platform)
    for value, written in ((2.9e-4, 0.0), (3.1e-4, 3.1e-4), (-5e-4, 0.0)):
        res.values['coulomb'] = Estimate(value, 1e-4)
        assert identified_platform(res, 'x')['actuator']['coulomb'] == written, value


def test_on_a_distributed_beam_the_payload_is_the_tip_mass_and_the_effective_one_is_named(
        tmp_path, capsys):
    # the plant of a real arm: the carbon beam (6.9 g) distributed, two modes.  The
    # single-mass reading c / (w0^2 l^2) is the effective payload, about 0.24 m_b heavier
    # (measured +1.96 g, 12 of its standard errors); corrected through the clamped beam's
    # first mode the payload is the tip mass within 4 standard errors, and with the tip mass
    # weighed the stiffness and the motor constants are (massless: c 87 and jm 13 standard
    # errors off)
    overrides = ['noise.strain_variance=1e-5', 'model={type: distributed, modes: 2}']
    sc = load_scenario(SCENARIO, overrides)
    bag = _bag(tmp_path, overrides)
    truth = _truth(sc)
    found = _identify(capsys, bag, beam='distributed')
    assert found['beam'] == 'distributed'
    _assert_within(found, {'payload': truth['payload']})
    m_b = sc.platform.link.mass
    extra = found['effective_payload']['value'] - found['payload']['value']
    # Rayleigh's 33/140 of the beam for a heavy tip (m / m_b = 8.8 here: the exact clamped
    # participation measured 0.2359, 0.08 % above it) and the identified c's error (+0.55 %): 2 %
    assert extra / m_b == pytest.approx(33 / 140, rel=0.02)
    assert any(n.startswith('payload: the tip mass') and 'effective payload' in n
               for n in found['notes'])
    massless = _identify(capsys, bag)
    assert abs(massless['payload']['value'] - truth['payload']) > 4 * massless['payload']['std']
    weighed = _identify(capsys, bag, '--payload', str(sc.payload), beam='distributed')
    _assert_within(weighed, {k: truth[k] for k in ('stiffness', 'jm', 'nu', 'km')})
    assert any(n.startswith('stiffness: ') for n in weighed['notes'])
    flat = _identify(capsys, bag, '--payload', str(sc.payload))
    assert abs(flat['stiffness']['value'] - truth['stiffness']) > 4 * flat['stiffness']['std']


def test_a_beam_driven_past_its_linear_range_is_warned_about_and_a_small_drive_is_not(
        tmp_path, capsys, monkeypatch):
    # the glass arm's (2.67) law (Table 2.6) hardens with the deflection: a record made
    # outside the planner (its deflection check switched off, as a user's own experiment
    # would be) with 0.2 rad moves deflects the beam 0.3-0.5 rad and the single-mass w0
    # comes out high by more than four of its standard errors (measured +1.3 %, 4.9); the
    # linearity check must say so.  At the planner's 0.04 rad the same plant is linear
    # enough: no warning and w0 within four standard errors of the small-deflection sqrt(alpha)
    from flexarm_core.models.nonlinear import nonlinear_model
    monkeypatch.setattr(experiment, 'check_feasible', lambda *a, **k: None)
    base = ['noise.strain_variance=1e-5', 'model={type: nonlinear}']
    large = ['platform=glass_fibre', 'reference.amplitude=0.2']   # the scenario's 12 moves
    for over, linear in ((base + large, False), (base + SETTINGS['glass_fibre'], True)):
        sc = load_scenario(SCENARIO, over)
        w_small = math.sqrt(nonlinear_model(sc.platform, sc.payload).alpha)   # (2.67), d -> 0
        found = _identify(capsys, _bag(tmp_path, over, name=f'linear_{linear}'))
        w0 = found['natural_frequency']
        said = [w for w in found['warnings'] if w.startswith('the beam is not linear')]
        check = found['fit']['link']['linearity']
        if linear:
            assert not said, said
            assert abs(check['cubic_t']) <= identification.NONLINEAR_T
            assert abs(w0['value'] - w_small) <= 4.0 * w0['std']
        else:
            assert abs(w0['value'] - w_small) > 4.0 * w0['std'], 'needs a misleading record'
            assert len(said) == 1 and 'natural_frequency' in said[0], found['warnings']
            # hardening: the large deflections ring faster, by more than their errors
            spread = math.hypot(check['low_std'], check['high_std'])
            assert check['high'] - check['low'] > 2.0 * spread


def test_a_second_mode_that_dominates_the_gauge_is_named_and_the_first_is_still_fitted(
        tmp_path, capsys):
    # the chapter 4 duraluminium arm (3 kg payload) with its beam distributed: the root gauge
    # sees the beam's curvature, and the second mode holds most of its power.  The fit must
    # take the first mode (it refused the record before: "no beam vibration", the gauge's
    # peak above the Nyquist limit of the link fit), name the other mode at the distributed
    # model's own second frequency, and still give the payload and stiffness within four
    # standard errors (the clamped-beam reading of --beam distributed)
    from flexarm_core.models.distributed import mode_frequencies
    over = (['noise.strain_variance=1e-5', 'model={type: distributed, modes: 2}']
            + SETTINGS['duraluminium_ch4'])
    sc = load_scenario(SCENARIO, over)
    found = _identify(capsys, _bag(tmp_path, over), beam='distributed')
    p, link = sc.platform, sc.platform.link
    _, omega, _ = mode_frequencies(link.ei, link.mass / link.length, link.length,
                                   p.actuator.j_link, sc.payload, p.payload.inertia, 2)
    f2 = float(omega[1]) / (2.0 * math.pi)
    said = [w for w in found['warnings'] if w.startswith('the gauge rings at')]
    assert len(said) == 1, found['warnings']
    # the warning's frequency (printed to three digits) is the model's
    assert re.match(r'the gauge rings at (\d+) Hz too', said[0]).group(1) == f'{f2:.3g}'
    # the resonance within one Welch bin (0.125 Hz) of it, holding most of the power
    strong = found['fit']['link']['resonances'][0]
    assert abs(strong['frequency'] - f2) <= 0.125 and strong['power'] > 0.5
    _assert_within(found, {k: _truth(sc)[k] for k in ('payload', 'stiffness', 'jm', 'nu')})


@pytest.mark.parametrize('platform', ['carbon_fibre', 'duraluminium'])
def test_a_linear_single_mass_arm_gets_no_model_fit_warning(platform, tmp_path, capsys):
    # on the plants the single-mass model is exact, neither check may fire (three noise
    # seeds each: the cubic term's ratio measured within 2.1 over twelve records)
    for seed in (0, 1, 2):
        over = ['noise.strain_variance=1e-5', f'noise.seed={seed}'] + SETTINGS[platform]
        found = _identify(capsys, _bag(tmp_path, over, name=f's{seed}'))
        assert not [w for w in found['warnings'] if w.startswith(('the beam is not linear',
                                                                  'the gauge rings at'))]
        assert abs(found['fit']['link']['linearity']['cubic_t']) < identification.NONLINEAR_T


def _record(overrides):
    # the experiment of SCENARIO with ``overrides``, as identify reads it
    sc = load_scenario(SCENARIO, overrides)
    run, _ = sc.run()
    cal = sc.sensors().calibration
    data = ExperimentData(run.t, run.measured_theta_m[0],
                          run.measured_g_coup[0] * cal.gain + cal.offset, run.command[0])
    return sc, data


def _coarse_platform(tmp_path, factor):
    data = yaml.safe_load((ROOT / 'config' / 'platforms' / 'carbon_fibre.yaml').read_text())
    data['name'] = f'carbon_encoder_x{factor}'
    data['sensors']['encoder_resolution'] *= factor
    path = tmp_path / f'{data["name"]}.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_gauge_noise_is_measured_at_its_level_past_a_resonance_in_the_band():
    # white noise of 0.01 V at 500 Hz sampling, with a strong 200 Hz sine in the top band:
    # the median of Welch's density there is the noise's (a median of chi^2 bins with about
    # 40 degrees of freedom is 1.7 % low: tolerance 5 %)
    rng = np.random.default_rng(0)
    dt = 0.002
    t = np.arange(12500) * dt
    noise = 0.01 * rng.standard_normal(len(t))
    for extra in (0.0, 0.5 * np.sin(2 * np.pi * 200.0 * t)):
        found = identification.gauge_noise_std(noise + extra + 3.0, dt)
        assert found == pytest.approx(0.01, rel=0.05)


@pytest.mark.parametrize('factor', [1, 10])
def test_a_noise_free_record_is_covered_by_the_method_error_its_hac_errors_leave_out(
        factor, tmp_path):
    # without gauge noise the HAC standard errors are tiny and the encoder's quantisation
    # (which moves the estimates by the phase at which the counts fall: measured on the true
    # arm at phases 0, 0.3, 0.7 counts, damping +6.1, -4.4, -4.3 of its HAC errors) is the
    # whole error: the HAC errors alone leave the truth beyond four of them, the reported
    # ones (with the replays' type-B term) hold every value within four.  The 10 x coarser
    # encoder (the case: damping +12.7 %) likewise
    over = ['noise.strain_variance=0']
    if factor != 1:
        over.append(f'platform={_coarse_platform(tmp_path, factor)}')
    sc, data = _record(over)
    res = identify(data, sc.platform, beam='massless')
    truth = _truth(sc)
    worst_a = 0.0
    for key, true in truth.items():
        est = res.values[key]
        if est.given:
            continue
        assert est.std == pytest.approx(math.hypot(est.std_a, est.std_b), rel=1e-12)
        worst_a = max(worst_a, abs(est.value - true) / est.std_a)
    assert worst_a > 4.0, 'needs a record the HAC errors do not cover'
    _assert_within({k: e.as_dict() for k, e in res.values.items()}, truth)
    assert res.method_error['replays'] == identification.REPLAYS


def test_the_records_motor_pd_is_read_from_it_as_its_two_taps(tmp_path):
    # the experiment's loop is the motor PD (3.4) with a = 0.02 s and a backward-difference
    # velocity: V = nr (Kpm (theta_rm - theta_m) - Kvm (theta_m - theta_m[k-1]) / T), so the
    # command answers the encoder with -nr (Kpm + Kvm / T) and nr Kvm / T, nothing else, and
    # not the gauge (compensate_coupling false).  The reference's moves leave little above
    # 0.1 fs (the fit's band): the two taps to 1e-5, every other tap under 1e-4 of them
    # (measured: 1e-9 and 1.7e-5), the command's fast part explained to 1e-6
    from flexarm_ros.cli.identify import experiment_from_bag
    data, _, _ = experiment_from_bag(_bag(tmp_path, []))
    act = load_platform('carbon_fibre').actuator
    a, dt = 0.02, 0.002
    kpm = act.jm / (a ** 2 * act.km)                                  # (3.4)
    kvm = 2.0 * a * kpm - act.nu / act.km
    taps, explained = identification.record_feedback(data, 12)
    np.testing.assert_allclose(taps[:2], [-act.nr * (kpm + kvm / dt), act.nr * kvm / dt],
                               rtol=1e-5)
    np.testing.assert_allclose(taps[2:], 0.0, atol=1e-4 * act.nr * kvm / dt)
    assert explained > 1.0 - 1e-6


def test_a_late_record_gets_the_method_error_of_its_delay(tmp_path, capsys):
    # the case: a record 12 samples late (searched to 14, found) leaves jm beyond 50
    # of its HAC standard errors (the five-point derivatives and the filter meet a command
    # shifted against the motion: -0.04 %); the replays, made with the identified delay,
    # show the same error (their mean within 10 % of it) and the reported standard error
    # holds jm, nu, payload and stiffness within four
    bag = _late_record(tmp_path, 12)
    sc = load_scenario(SCENARIO, ['command_delay=12'])
    truth = _truth(sc)
    found = _identify(capsys, bag, '--max-delay', '14')
    assert found['fit']['motor']['delay'] == 12
    # 24 ms late, the loop limit-cycles at the amplifier's limit (2 V, 66 % of the samples):
    # no linear feedback of the samples explains the command, so the replays drive the arm
    # with the record's commands, and do not reproduce Coulomb friction's error (+6e-5 N m,
    # 10 HAC standard errors: they see a fifth of it); the saturation's warning names it
    assert found['method_error']['feedback'] == 'open-loop'
    text = ' '.join(found['warnings'])
    at_limit = re.search(r'amplifier limit \(2 V\) in (\d+) ?% of the samples', text)
    assert at_limit and int(at_limit.group(1)) > 100 * identification.SATURATION_WARN, text
    assert re.search(r'\bcoulomb\b.*biased beyond their standard errors', text), text
    jm = found['jm']
    assert abs(jm['value'] - truth['jm']) > 50 * jm['std_a'], 'needs a method error'
    mean = found['method_error']['mean_error']['jm']
    assert mean == pytest.approx(jm['value'] - truth['jm'], rel=0.1)
    _assert_within(found, {k: truth[k] for k in ('jm', 'nu', 'payload', 'stiffness',
                                                 'natural_frequency', 'gauge_gain')})


def test_replays_are_reported_apart_and_refused_out_of_range_before_the_bag_is_read(
        tmp_path, capsys):
    bag = _bag(tmp_path, [])
    found = _identify(capsys, bag, '--out', str(tmp_path / 'arm.yaml'))
    for key in ('natural_frequency', 'jm', 'payload'):
        est = found[key]
        assert est['std'] == pytest.approx(math.hypot(est['std_a'], est['std_b']), rel=1e-12)
    kept = yaml.safe_load((tmp_path / 'arm.yaml').read_text())['identification']
    assert kept['jm']['std_b'] == pytest.approx(found['jm']['std_b'], rel=1e-12)
    # the text output says which standard error is which, and how the replays ran
    capsys.readouterr()
    assert flexarm(['identify', str(bag), '--beam', 'massless']) == 0
    text = capsys.readouterr().out
    assert re.search(r'\n  jm +\S+ \+- +\S+ kg m\^2  \(A \S+, B \S+\)\n', text), text
    assert re.search(r'measured on 8 replays of the identified arm \(closed-loop, the '
                     r"record's own feedback explaining (100\.0|99\.\d)%", text), text
    bare = _identify(capsys, bag, '--replays', '0')
    assert 'std_b' not in bare['jm'] and bare['method_error'] is None
    assert bare['jm']['std'] == pytest.approx(found['jm']['std_a'], rel=1e-12)
    assert bare['jm']['value'] == pytest.approx(found['jm']['value'], rel=1e-12)
    for bad in ('-1', str(identification.MAX_REPLAYS + 1)):
        capsys.readouterr()
        assert flexarm(['identify', str(tmp_path / 'no_such_bag'), '--replays', bad]) == 2
        err = capsys.readouterr().err
        assert f'--replays: must be an integer in [0, {identification.MAX_REPLAYS}]' in err
    with pytest.raises(ConfigError, match='replays: must be at most 64'):
        identify(ExperimentData(*([np.arange(300) * 0.002] * 4)), load_platform('carbon_fibre'),
                 replays=65)
    with pytest.raises(ConfigError, match=r'seed: must be an integer >= 0, got -1'):
        identify(ExperimentData(*([np.arange(300) * 0.002] * 4)), load_platform('carbon_fibre'),
                 seed=-1)
