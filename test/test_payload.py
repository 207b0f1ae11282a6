"""Chapter 5: payload estimator and adaptive PD (Tables 5.1, 5.2, 5.4, 5.6, 5.7)."""

import numpy as np
import pytest

from flexarm_core.control.adaptive import (design_pd, DESIGN_POLE, interpolate_gains,
                                           recover_design, TABLE_5_6)
from flexarm_core.control.pid import pd_characteristic
from flexarm_core.errors import ConfigError
from flexarm_core.estimation import (EstimatorConfig, EstimatorModel, PayloadEstimator,
                                     tip_estimate)
from flexarm_core.platforms import load_platform
from flexarm_core.scenario import scenario_from_dict

PAYLOADS = [0.02134, 0.06082, 0.09982, 0.15023, 0.19992]


@pytest.fixture(scope='module')
def carbon():
    return load_platform('carbon_fibre')


def _open_loop_ramp(m, model='single_mass', **extra):
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=m, model=dict(type=model, **extra),
        sample_time=0.002, duration=1.0, reference=dict(type='ramp', target=5.0, slope=1.0),
        controller=dict(type='motor_pd', a=0.02, compensate_coupling=True),
        sensors={'encoder': False}))
    return sc.run()[0]


def _estimate(res, model, **cfg):
    est = PayloadEstimator(model, EstimatorConfig(0.002, **cfg))
    for k in range(len(res.t)):
        st = est.update(res.measured_theta_m[:, k], res.measured_g_coup[:, k], res.t[k])
    return st


@pytest.mark.parametrize('m', PAYLOADS)
def test_open_loop_ramp_estimates_each_payload_within_1_percent_before_04_s(carbon, m):
    res = _open_loop_ramp(m)
    model = EstimatorModel.single_mass(carbon.link.length, carbon.link.stiffness)
    st = _estimate(res, model, rule='printed', window=40, sigma_m=1e-3)
    assert st.accepted[0] and st.time_accepted[0] < 0.4
    assert st.payload[0] == pytest.approx(m, rel=0.01)
    filt = _estimate(res, model, rule='printed', window=40, sigma_m=1e-3, wf=10.0)
    assert filt.accepted[0] and filt.time_accepted[0] < 0.4
    assert filt.payload[0] == pytest.approx(m, rel=0.02)


TABLE_5_2 = [9.47, 2.60, 2.03, 0.82, 0.08]
"""Table 5.2: relative error (%) of the single-mass estimator on the two-mass plant."""


def _single_mass_errors(carbon, plant, **extra):
    model = EstimatorModel.single_mass(carbon.link.length, carbon.link.stiffness)
    errors = []
    for m in PAYLOADS:
        st = _estimate(_open_loop_ramp(m, model=plant, **extra), model, wf=10.0,
                       beam_mass=carbon.link.mass)
        assert st.accepted[0]
        errors.append(100 * (st.payload[0] / m - 1))
    return np.array(errors)


TABLE_5_1 = np.array([20.66, 59.54, 98.16, 148.16, 197.55])      # g, p. 127


def _thesis_setup_estimates(carbon, gauge=1.0, stiffness=1.0):
    """Table 5.1's estimates (g) in the thesis setup: no filter, 40 estimates, std < 1 g.

    The gauge's torque reading and the estimator's c are scaled by the given factors.
    """
    model = EstimatorModel.single_mass(carbon.link.length, carbon.link.stiffness * stiffness)
    out = []
    for m in PAYLOADS:
        res = _open_loop_ramp(m)
        est = PayloadEstimator(model, EstimatorConfig(0.002, wf=None, rule='printed',
                                                      window=40, sigma_m=1e-3))
        for k in range(len(res.t)):
            st = est.update(res.measured_theta_m[:, k], gauge * res.measured_g_coup[:, k],
                            res.t[k])
        assert st.accepted[0]
        out.append(st.payload[0] * 1e3)
    return np.array(out)


def test_table_5_1s_under_reading_is_a_torque_reading_1_percent_low_with_c_075_percent_low(
        carbon):
    # Table 5.1's estimates lie 1.2-3.2 % under the payloads, flexarm's at most 0.9 %; of the
    # differences an implementation can have (docs/chapter5.md: Km, the window, T, the
    # filter, G a sample early or late, the gauge's gain, the estimator's c), one pair found
    # by a 0.25 % grid search reproduces all five rows: the gauge reading 1.0 % low and the
    # estimator's stiffness 0.75 % low.  Judged at 0.2 points: the search's residual (0.14
    # points at most) and half its grid step
    grams = np.array(PAYLOADS) * 1e3
    printed = 100 * (TABLE_5_1 / grams - 1)                          # % of the payload
    plain = 100 * (_thesis_setup_estimates(carbon) / grams - 1)
    assert np.max(np.abs(plain - printed)) > 1.0                     # the bias to explain
    both = 100 * (_thesis_setup_estimates(carbon, gauge=0.99, stiffness=0.9925) / grams - 1)
    np.testing.assert_allclose(both, printed, rtol=0, atol=0.2)


def test_two_mass_plant_with_the_corrected_single_mass_estimator_reproduces_table_5_2(carbon):
    errors = _single_mass_errors(carbon, 'two_mass')
    # row by row within 2.5 percentage points of Table 5.2 (8.5, 4.2, 2.6, 0.3, 1.9 % here):
    # the composite beam's mass is not tabulated (THESIS-NOTES: ~6.9 g assumed), and the
    # correction m = m_e - m_b/4 and the plant's tip mass both depend on it
    np.testing.assert_allclose(errors, TABLE_5_2, rtol=0, atol=2.5)
    # largest for the lightest payload, as the thesis says (the beam mass interferes most)
    assert abs(errors[0]) == max(abs(errors))


def test_two_mass_estimator_5_33_is_exact_on_the_two_mass_plant(carbon):
    model = EstimatorModel.two_mass(carbon.link.ei, carbon.link.length, carbon.link.mass / 2)
    for m in (0.02134, 0.19992):
        res = _open_loop_ramp(m, model='two_mass')
        st = _estimate(res, model, rule='printed', window=40, wf=30.0)
        # the two-mass plant's tip carries m + m_b/4 (section 2.4.3)
        assert st.payload[0] == pytest.approx(m + carbon.link.mass / 4, rel=0.02)


def test_the_distributed_plant_gives_the_estimates_of_the_lumped_two_mass_plant(carbon):
    # two models of the same beam (modal, two modes, against two lumped masses): the
    # single-mass estimator reads both alike, within 1 percentage point per payload (0.1-0.7
    # apart here).  Table 5.4's ~10 % for every payload does not reproduce: here the error
    # falls with the payload as on the two-mass plant (8.1 % at 21 g, 1-2.6 % from 150 g)
    distributed = _single_mass_errors(carbon, 'distributed', modes=2)
    lumped = _single_mass_errors(carbon, 'two_mass')
    np.testing.assert_allclose(distributed, lumped, rtol=0, atol=1.0)


def test_tip_estimate_is_2_68():
    np.testing.assert_allclose(tip_estimate([0.5, 1.0], [0.1, -0.2], 2.0), [0.45, 1.1])


def test_bad_estimator_settings_are_refused():
    with pytest.raises(ConfigError, match=r'estimator\.window: must be an integer >= 2'):
        EstimatorConfig(0.002, window=-3)
    with pytest.raises(ConfigError, match=r'estimator\.sigma_m: must be > 0'):
        EstimatorConfig(0.002, sigma_m=0.0)
    with pytest.raises(ConfigError, match=r'estimator\.wf: must be > 0'):
        EstimatorConfig(0.002, wf=-1.0)


def test_nan_samples_are_skipped_and_counted_never_output(carbon):
    model = EstimatorModel.single_mass(carbon.link.length, carbon.link.stiffness)
    res = _open_loop_ramp(0.06082)
    est = PayloadEstimator(model, EstimatorConfig(0.002, rule='printed', window=40))
    for k in range(len(res.t)):
        th = res.measured_theta_m[:, k].copy()
        if k % 7 == 3:
            th[:] = np.nan
        st = est.update(th, res.measured_g_coup[:, k], res.t[k])
        assert np.all(np.isfinite(st.mean)) and np.all(np.isfinite(st.std))
        assert not np.any(st.accepted & ~(st.payload > 0))
    assert st.skipped['non_finite'][0] == len([k for k in range(len(res.t)) if k % 7 == 3])
    assert st.skipped['small_denominator'][0] > 0   # the start of the ramp: no acceleration


@pytest.mark.parametrize('wf', [None, 10.0])
@pytest.mark.parametrize('model_name', ['single_mass', 'two_mass'])
def test_the_batch_of_one_path_equals_the_batched_estimator_column_by_column(
        carbon, wf, model_name):
    models = {'single_mass': EstimatorModel.single_mass(carbon.link.length,
                                                        carbon.link.stiffness),
              'two_mass': EstimatorModel.two_mass(carbon.link.youngs_modulus * carbon.link.iz,
                                                  carbon.link.length, carbon.link.mass / 2)}
    model = models[model_name]
    res = _open_loop_ramp(0.09982)
    rng = np.random.default_rng(4)
    n = len(res.t)
    th = res.measured_theta_m[0][:, None] + 1e-9 * rng.standard_normal((n, 3))
    g = res.measured_g_coup[0][:, None] + 1e-8 * rng.standard_normal((n, 3))
    th[7::13, 1] = np.nan                           # NaN samples in one column
    cfg = EstimatorConfig(0.002, wf=wf, window=40)
    batched = PayloadEstimator(model, cfg, batch=3)
    ones = [PayloadEstimator(model, cfg) for _ in range(3)]
    for k in range(n):
        b = batched.update(th[k], g[k], res.t[k])
        for j, est in enumerate(ones):
            o = est.update(th[k, j:j + 1], g[k, j:j + 1], res.t[k])
            for key in ('estimate', 'mean', 'std', 'payload', 'time_accepted'):
                np.testing.assert_allclose(getattr(o, key)[0], getattr(b, key)[j],
                                           rtol=1e-12, atol=1e-15, equal_nan=True,
                                           err_msg=f'{key} at sample {k}, column {j}')
            assert o.accepted[0] == b.accepted[j]
            assert {kk: v[0] for kk, v in o.skipped.items()} == \
                {kk: v[j] for kk, v in b.skipped.items()}
    if model_name == 'single_mass':              # the acceptance path is exercised too
        assert b.accepted[[0, 2]].all()       # (held NaN samples spoil column 1)


def test_table_5_6_gains_give_no_overshoot_for_every_payload(carbon):
    from scipy import signal
    t = np.linspace(0, 6, 6001)
    for m, kp, kv in TABLE_5_6:
        den = pd_characteristic(kp, kv, 0.02, carbon.omega0(m))
        _, y = signal.step(([1 + kp], den), T=t)
        assert y.max() < 1 + 1e-4                       # Mp = 0 (to 0.01 %)


def test_table_5_6_gains_between_rows_are_numpys_linear_interpolation_and_rows_are_exact():
    rows = np.array(TABLE_5_6)
    for m, kp, kv in rows:                             # the printed rows, as printed
        assert interpolate_gains(m) == (pytest.approx(kp, abs=1e-12),
                                        pytest.approx(kv, abs=1e-12))
    # between rows: numpy.interp of the printed columns (another implementation)
    for m in np.linspace(rows[0, 0], rows[-1, 0], 41):
        kp, kv = interpolate_gains(float(m))
        assert kp == pytest.approx(np.interp(m, rows[:, 0], rows[:, 1]), abs=1e-12)
        assert kv == pytest.approx(np.interp(m, rows[:, 0], rows[:, 2]), abs=1e-12)


def test_every_row_of_table_5_6_is_a_double_pole_at_ln_50_the_2_percent_one_second_rule():
    assert DESIGN_POLE == pytest.approx(np.log(50.0), rel=1e-12)
    for _, kp, kv in TABLE_5_6:
        w0, sigma = recover_design(kp, kv, 0.02)
        # the table's gains, rounded to 4 digits, agree with sigma = ln(1/0.02)/1 s to 0.05 %
        assert sigma == pytest.approx(np.log(50.0), rel=5e-4)


@pytest.mark.parametrize('m', [0.02134, 0.06082, 0.2, 0.5])
def test_design_pd_puts_a_double_pole_at_minus_ln_50_on_the_block_diagram_loop(carbon, m):
    # checked on python-control's closed loop of the blocks (motor loop 1/(1 + a s)^2,
    # beam w0^2/(s^2 + w0^2), the PD Kpe + Kve s on the tip), not on the code's polynomial:
    # Mp = 0 and 2 % settling in 1 s means the slowest poles a double real pair at -ln 50
    import control
    s = control.tf('s')
    w0 = carbon.omega0(m)
    kp, kv = design_pd(0.02, w0, ts=1.0)
    poles = control.poles(control.feedback(w0 ** 2 / ((1 + 0.02 * s) ** 2 * (s ** 2 + w0 ** 2)),
                                           kp + kv * s))
    slow = poles[np.argsort(-poles.real)][:2]
    # a double root splits by ~sqrt(eps) in floating point
    np.testing.assert_allclose(slow, [-np.log(50.0)] * 2, atol=1e-5)
    assert np.all(poles.real < 0)


def test_design_pd_at_the_listed_payloads_and_the_masses_table_5_6_was_computed_for(carbon):
    kp, kv = design_pd(0.02, carbon.omega0(0.02134))          # the light row: as listed
    assert kp == pytest.approx(-0.9227, rel=1e-3) and kv == pytest.approx(0.003248, rel=1e-2)
    # the other rows were computed for other masses (docs/chapter5.md): within 4 % as listed
    masses = []
    for m, kp, kv in TABLE_5_6:
        kp_d, kv_d = design_pd(0.02, carbon.omega0(m))
        assert kp_d == pytest.approx(kp, rel=0.04) and kv_d == pytest.approx(kv, rel=0.04)
        w0, _ = recover_design(kp, kv, 0.02)
        masses.append(carbon.link.stiffness / (w0 * carbon.link.length) ** 2)
    # regression guard (a snapshot of recover_design, docs/chapter5.md), beside the anchored
    # light row above and the double-pole test: the masses the rows were computed for
    np.testing.assert_allclose(masses, [0.02135, 0.05926, 0.09722, 0.15471, 0.20202],
                               rtol=1e-3)
    # vectorised over payloads, and the bad inputs named
    kps, kvs = design_pd(0.02, np.array([carbon.omega0(0.05), carbon.omega0(0.1)]))
    assert kps.shape == (2,) and np.all(np.diff(kvs) > 0)
    with pytest.raises(ValueError, match='omega0'):
        design_pd(0.02, -1.0)
    with pytest.raises(ValueError, match='tol'):
        design_pd(0.02, 5.0, tol=1.5)


def _design_scenario(gains):
    return scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=0.3, model={'type': 'single_mass'},
        sample_time=0.002, duration=4.0, v_max=20.0, reference=dict(type='step', target=1.0),
        controller=dict(type='adaptive', a=0.02, compensate_coupling=True, gains=gains,
                        estimator=dict(model='single_mass', wf=10.0))))


def test_adaptive_gains_by_design_follow_the_estimate_beyond_the_table():
    sc = _design_scenario('design')
    res, _ = sc.run()
    m = res.logs['payload'][0, -1]
    assert m == pytest.approx(0.3, rel=0.05)              # 300 g: outside Table 5.6
    kp, kv = design_pd(0.02, np.sqrt(sc.platform.link.stiffness
                                     / (m * sc.platform.link.length ** 2)))
    assert res.logs['kp'][0, -1] == pytest.approx(kp, rel=1e-9)
    assert res.logs['kv'][0, -1] == pytest.approx(kv, rel=1e-9)
    # the designed loop does not overshoot (Mp = 0 up to the estimation transient)
    assert res.theta_t[0].max() < 1.01
    with pytest.raises(ValueError, match='controller.gains'):
        _design_scenario('fancy')


def _closed_loop(seeds, adapt=True, rule='relative', window=100):
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=0.06082, payloads=PAYLOADS,
        batch=seeds, model={'type': 'single_mass'}, sample_time=0.002, duration=4.0,
        v_max=20.0, reference=dict(type='step', target=1.0),
        controller=dict(type='adaptive', a=0.02, compensate_coupling=True, adapt=adapt,
                        estimator=dict(model='single_mass', wf=10.0, rule=rule,
                                       window=window)),
        noise={'strain_variance': 1e-5, 'seed': 11}))
    res, metrics = sc.run()
    return sc, res, metrics


def test_adaptive_pd_over_200_noise_seeds_per_payload_meets_table_5_7():
    sc, res, metrics = _closed_loop(200)
    pl = np.array(sc.run_payloads())
    acc = res.logs['payload'][:, -1]
    t_acc = np.argmax(np.isfinite(res.logs['payload']), axis=1) * 0.002
    for m in PAYLOADS:
        sel = pl == m
        a = acc[sel]
        assert np.mean(np.isfinite(a) & (t_acc[sel] <= 1.0)) >= 0.99
        assert abs(np.nanmean(a) / m - 1) < 0.10
        assert np.nanmax(np.abs(a / m - 1)) < 0.25
    # adaptive runs: no overshoot
    assert np.max(metrics['overshoot']) < 0.01


def test_nominal_pd_overshoots_about_14_percent_at_200_g_and_the_printed_rule_fails():
    sc, res, metrics = _closed_loop(20, adapt=False)
    pl = np.array(sc.run_payloads())
    assert 0.10 < np.mean(metrics['overshoot'][pl == 0.19992]) < 0.20
    sc, res, _ = _closed_loop(50, rule='printed', window=40)
    pl = np.array(sc.run_payloads())
    acc = np.isfinite(res.logs['payload'][:, -1])
    rates = {m: float(np.mean(acc[pl == m])) for m in PAYLOADS}
    assert rates[0.02134] > 0.9
    assert all(rates[m] < 0.1 for m in PAYLOADS[1:])


def test_the_window_statistics_are_numpys_mean_and_std_bit_for_bit():
    from flexarm_core.estimation import _mean_std
    rng = np.random.default_rng(11)
    for scale in (1e-3, 0.1, 1.0, 1e3):
        w = scale * (0.05 + 0.01 * rng.standard_normal(100))
        assert _mean_std(w) == (float(np.mean(w)), float(np.std(w)))


def test_the_chapter_5_report_puts_each_printed_estimate_beside_ours_in_both_setups():
    # the committed page (test_reproduce.py checks that flexarm reproduce regenerates it)
    from pathlib import Path
    page = Path(__file__).resolve().parents[1] / 'docs' / 'results' / 'chapter5.md'
    text = page.read_text()
    assert 'Setups' in text and 'few %' not in text
    rows = [[c.strip() for c in r.split('|')[1:-1]] for r in text.splitlines()
            if r.startswith('| Table 5.')]
    per_table: dict[str, int] = {}
    for r in rows:
        per_table[r[0].split()[1]] = per_table.get(r[0].split()[1], 0) + 1
    # Tables 5.1-5.5 and 5.7 x 5 payloads x 2 setups; 5.6: 2 gains x 5 + the design rule;
    # 5.8 (experiments) x 5
    assert per_table == {'5.1': 10, '5.2': 10, '5.3': 10, '5.4': 10, '5.5': 10,
                         '5.6:': 11, '5.7': 10, '5.8': 5}
    diff: dict[tuple[str, str], list] = {}
    for name, thesis, _src, ours, *_ in rows:
        if name.startswith(('Table 5.6', 'Table 5.8')):
            continue
        table, setup = name.split()[1], 'thesis' if 'thesis setup' in name else 'flexarm'
        diff.setdefault((table, setup), []).append(
            float(ours) / float(thesis) - 1 if ours[0].isdigit() else None)
    # flexarm's setup: Tables 5.1 and 5.2 within 2.5 % of the printed estimates (the beam
    # mass, not tabulated, and the filter the thesis leaves out); 5.4 and 5.7 do not
    assert max(abs(d) for d in diff['5.1', 'flexarm'] + diff['5.2', 'flexarm']) < 0.025
    # the thesis' own setup (no filter, window 40, 1 g): accepted on the single-mass plant,
    # (nearly) never on the two-mass and 2-mode plants, nor with gauge noise above the
    # lightest load
    assert all(d is not None for d in diff['5.1', 'thesis'])
    assert diff['5.2', 'thesis'] == diff['5.4', 'thesis'] == diff['5.5', 'thesis'] == [None] * 5
    assert diff['5.3', 'thesis'][1:] == [None] * 4
    assert diff['5.7', 'thesis'][1:] == [None] * 4
