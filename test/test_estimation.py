"""The payload estimator's pieces checked against mechanics and its documented rules.

Written for the survivors of the mutation run on flexarm_core/estimation.py
(benchmarks/mutation.py): the models of (5.30) and (5.33) against the statics of a
cantilever, the discrete estimator on signals whose backward differences are exact, the
acceptance rules at their boundaries, and the scenario mapping's defaults and refusals.
Both paths of the estimator (a batch of one on floats, the batched arrays) are run where
they differ.
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from flexarm_core.errors import ConfigError
from flexarm_core.estimation import (default_wf, estimator_from_config, EstimatorConfig,
                                     EstimatorModel, PayloadEstimator, tip_estimate)
from flexarm_core.platforms import load_platform

DT = 0.002
BATCHES = [1, 3]        # the float path of a batch of one, and the batched arrays


def _cantilever(ei, length, masses, positions, s):
    """Root moment G and rigid-rotation-free deflections of a massless cantilever.

    A massless Euler-Bernoulli beam clamped on the hub, which turns by theta_m = 1, with
    point masses at ``positions``; at the complex frequency ``s`` the masses' inertial
    forces load the beam through its flexibility coefficients (Maxwell: a point load P at
    b deflects the beam at x <= b by P x^2 (3 b - x) / (6 E I)).  Returns G, the moment the
    beam exerts on the hub (sum of x_i times the force on mass i), and the masses'
    absolute positions.
    """
    x = np.asarray(positions, dtype=float)
    n = len(x)
    a = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            lo, hi = min(x[i], x[j]), max(x[i], x[j])
            a[i, j] = lo ** 2 * (3 * hi - lo) / (6 * ei)
    m = np.diag(masses)
    y = np.linalg.solve(np.eye(n) + s ** 2 * a @ m, x * 1.0)     # y = x theta_m - A P
    g = s ** 2 * np.sum(x * np.asarray(masses) * y)
    return g, y


def _ratio(model, theta_m, g, s):
    num = sum((am * theta_m + ag * g) * s ** j
              for j, (am, ag) in enumerate(zip(model.a_m, model.a_g)))
    den = sum((bm * theta_m + bg * g) * s ** j
              for j, (bm, bg) in enumerate(zip(model.b_m, model.b_g)))
    return num / den


@pytest.mark.parametrize('s', [0.3j, 2 + 1j, 5.0, 17j, 40 - 3j])
def test_the_two_mass_model_reads_the_tip_mass_of_a_cantilever_with_a_mass_at_mid_span(s):
    # (5.33): whatever the frequency, N/D is the tip mass of the beam carrying m1 at l/2
    ei, length, m1, tip = 0.31, 0.71, 0.021, 0.053
    g, _ = _cantilever(ei, length, [m1, tip], [length / 2, length], s)
    model = EstimatorModel.two_mass(ei, length, m1)
    ratio = _ratio(model, 1.0, g, s)
    np.testing.assert_allclose(ratio.real, tip, rtol=1e-9)
    assert abs(ratio.imag) < 1e-9 * tip
    assert model.order == 4


@pytest.mark.parametrize('s', [0.3j, 2 + 1j, 9.0])
def test_the_single_mass_model_reads_the_tip_mass_of_a_cantilever(s):
    # (5.30) with the root stiffness c = 3 E I / l of a massless cantilever
    ei, length, tip = 0.31, 0.71, 0.053
    g, y = _cantilever(ei, length, [tip], [length], s)
    model = EstimatorModel.single_mass(length, 3 * ei / length)
    np.testing.assert_allclose(_ratio(model, 1.0, g, s).real, tip, rtol=1e-9)
    assert model.order == 2


def test_the_tip_estimate_is_the_tip_angle_of_the_cantilever():
    # (2.68) theta_te = theta_m - G / c: on the loaded beam (a real s: real signals), the
    # tip's angle y / l
    ei, length, tip = 0.31, 0.71, 0.053
    g, y = _cantilever(ei, length, [tip], [length], 9.0)
    np.testing.assert_allclose(tip_estimate(1.0, g, 3 * ei / length), y[0] / length,
                               rtol=1e-12)
    np.testing.assert_allclose(tip_estimate([1, 2], [0, 0], 3), [1.0, 2.0], rtol=0)


@pytest.mark.parametrize('build, bad', [
    (lambda v: EstimatorModel.two_mass(v, 0.7, 0.02), 'ei'),
    (lambda v: EstimatorModel.two_mass(0.3, v, 0.02), 'length'),
    (lambda v: EstimatorModel.two_mass(0.3, 0.7, v), 'm1'),
    (lambda v: EstimatorModel.single_mass(v, 1.0), 'length'),
    (lambda v: EstimatorModel.single_mass(0.7, v), 'stiffness'),
    (lambda v: tip_estimate(0.1, 0.2, v), 'stiffness'),
])
def test_a_model_refuses_a_non_positive_constant_naming_it(build, bad):
    with pytest.raises(ValueError, match=rf'^{bad}: '):
        build(0.0)


def _quadratic_stream(est, n, a=0.5, g0=0.02, t=True, first=None):
    """theta_m = a t^2, G = g0: every backward second difference is exactly 2 a."""
    st = None
    for k in range(n):
        tk = k * DT
        th, g = a * tk ** 2, g0
        if k == 0 and first is not None:
            th, g = first
        st = est.update(np.full(est.batch, th), np.full(est.batch, g), tk if t else None)
    return st


@pytest.mark.parametrize('batch', BATCHES)
def test_on_exact_differences_each_estimate_is_g_over_l2_times_the_acceleration(batch):
    # (5.30) without a filter: D = l^2 (2 a - 0), N = g0, so m = g0 / (2 a l^2) exactly
    length, a, g0 = 0.7, 0.5, 0.02
    est = PayloadEstimator(EstimatorModel.single_mass(length, 1.3), EstimatorConfig(DT),
                           batch)
    st = _quadratic_stream(est, 50, a, g0)
    np.testing.assert_allclose(st.estimate, g0 / (2 * a * length ** 2), rtol=1e-9)
    assert np.all(st.skipped['small_denominator'] == 0)
    assert np.all(st.skipped['non_finite'] == 0)


@pytest.mark.parametrize('batch', BATCHES)
def test_without_stamps_the_acceptance_time_counts_samples_of_dt(batch):
    # t omitted: sample k is at k dt; the same stream stamped gives the same time
    cfg = EstimatorConfig(DT, window=5, rule='printed')
    times = []
    for stamped in (True, False):
        est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), cfg, batch)
        st = _quadratic_stream(est, 40, t=stamped)
        times.append(st.time_accepted)
    assert np.all(np.isfinite(times[0]))
    np.testing.assert_array_equal(times[0], times[1])
    # the stamps handed in are used as given (an offset clock moves the time with it)
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), cfg, batch)
    for k in range(40):
        st = est.update(np.full(batch, 0.5 * (k * DT) ** 2), np.full(batch, 0.02),
                        100.0 + k * DT)
    np.testing.assert_allclose(st.time_accepted, times[0] + 100.0, rtol=0, atol=1e-9)
    # accepted on the first sample whose window of 5 is full: 5 estimates after warm-up
    k_acc = int(round(times[0][0] / DT))
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), cfg, batch)
    st = _quadratic_stream(est, k_acc)
    assert not st.accepted[0]
    st = est.update(np.full(batch, 0.5 * (k_acc * DT) ** 2), np.full(batch, 0.02))
    assert st.accepted[0]
    assert int(np.sum(np.isfinite(st.estimate))) == batch


@pytest.mark.parametrize('batch', BATCHES)
@pytest.mark.parametrize('wf', [None, 10.0])
def test_a_non_finite_first_sample_is_read_as_zero_and_counted(batch, wf):
    # the first estimate still holds the first sample (and the filter all of them): every
    # estimate from the start equals the stream's whose first sample is 0
    cfg = EstimatorConfig(DT, wf=wf)
    model = EstimatorModel.single_mass(0.7, 1.3)
    runs = []
    for first in ((math.nan, math.nan), (0.0, 0.0)):
        est = PayloadEstimator(model, cfg, batch)
        ests = []
        for k in range(12):
            th, g = (0.5 * (k * DT) ** 2 + 1e-3, 0.02) if k else first
            st = est.update(np.full(batch, th), np.full(batch, g), k * DT)
            ests.append(st.estimate.copy())
        runs.append((np.array(ests), st.skipped['non_finite']))
    assert np.count_nonzero(np.isfinite(runs[1][0][:, 0])) >= 8
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert np.all(runs[0][1] == 1) and np.all(runs[1][1] == 0)


@pytest.mark.parametrize('batch', BATCHES)
def test_a_zero_denominator_is_skipped_even_with_no_fraction_asked(batch):
    # den_fraction 0: a D of exactly 0 (the motor at rest and no torque, after a motion) is
    # still skipped and counted, never divided by
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3),
                           EstimatorConfig(DT, den_fraction=0.0), batch)
    _quadratic_stream(est, 10)
    for k in range(10):
        st = est.update(np.full(batch, 1.0), np.full(batch, 0.0), (10 + k) * DT)
    assert np.all(np.isnan(st.estimate))
    assert np.all(st.skipped['small_denominator'] >= 5)


@pytest.mark.parametrize('batch', BATCHES)
def test_the_printed_rule_never_accepts_a_zero_mass(batch):
    # G = 0: every estimate is exactly 0, std 0 < sigma_m, but no payload of 0 kg
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3),
                           EstimatorConfig(DT, window=4, rule='printed'), batch)
    st = _quadratic_stream(est, 30, g0=0.0)
    np.testing.assert_array_equal(st.estimate, 0.0)
    assert not np.any(st.accepted)
    assert np.all(np.isnan(st.payload))


NOISE = np.random.default_rng(3).standard_normal(40) * 1e-9


def _noisy(est, n):
    """theta_m = t^2 / 2 and G = 0.02 N m plus a fixed noise: estimates that differ."""
    st, ests = None, []
    for k in range(n):
        tk = k * DT
        st = est.update(np.full(est.batch, 0.5 * tk ** 2), np.full(est.batch, 0.02 + NOISE[k]),
                        tk)
        ests.append(st.estimate[0])
    return st, np.asarray(ests)


def _at(limit_of, value):
    """The largest limit whose product with the window's scale is at most ``value``.

    Exactly ``value`` where a float gives it (always for the printed rule's scale 1), else
    the last one under it: either way the next float up exceeds ``value``.
    """
    x = value / limit_of
    while x * limit_of > value:
        x = math.nextafter(x, 0.0)
    while math.nextafter(x, math.inf) * limit_of <= value:
        x = math.nextafter(x, math.inf)
    return x


@pytest.mark.parametrize('batch', BATCHES)
@pytest.mark.parametrize('rule', ['printed', 'relative'])
def test_a_window_whose_std_equals_the_limit_is_not_accepted(batch, rule):
    # "until the standard deviation falls below a limit" (p. 110): strictly below
    window = 6
    model = EstimatorModel.single_mass(0.7, 1.3)
    _, ests = _noisy(PayloadEstimator(model, EstimatorConfig(DT, window=window), batch), 40)
    first = np.flatnonzero(np.isfinite(ests))[:window]
    w = ests[first]
    std, mean = float(np.std(w)), float(np.mean(w))
    assert std > 0
    key, scale = ('sigma_m', 1.0) if rule == 'printed' else ('rel_tol', abs(mean))
    equal = _at(scale, std)                 # std < limit fails here, passes one float up
    n = int(first[-1]) + 1           # the sample that fills the window
    st, _ = _noisy(PayloadEstimator(model, EstimatorConfig(DT, window=window, rule=rule,
                                                           **{key: equal}), batch), n)
    np.testing.assert_allclose(st.std, std, rtol=1e-12)
    assert not np.any(st.accepted)
    above = math.nextafter(equal, math.inf)
    st, _ = _noisy(PayloadEstimator(model, EstimatorConfig(DT, window=window, rule=rule,
                                                           **{key: above}), batch), n)
    assert np.all(st.accepted)
    np.testing.assert_allclose(st.payload, mean, rtol=1e-12)


@pytest.mark.parametrize('batch', BATCHES)
def test_the_beam_correction_takes_a_quarter_of_the_beam_mass(batch):
    # section 5.5.1: m = m_e - m_b / 4
    model = EstimatorModel.single_mass(0.7, 1.3)
    plain = _quadratic_stream(PayloadEstimator(model, EstimatorConfig(DT, window=5),
                                               batch), 30)
    corr = _quadratic_stream(PayloadEstimator(
        model, EstimatorConfig(DT, window=5, beam_mass=0.01), batch), 30)
    np.testing.assert_allclose(corr.payload, plain.payload - 0.0025, rtol=1e-12)


def test_the_filter_is_a_cascade_of_first_order_lags_primed_at_the_first_sample():
    # (5.36)-(5.37): F(z) = ((1 - e) z / (z - e))^r, r = 2 for (5.30), e = exp(-wf T);
    # checked against scipy's lfilter from the first sample's rest
    wf = 10.0
    e = math.exp(-wf * DT)
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), EstimatorConfig(DT, wf=wf))
    x = np.concatenate([np.full(5, 0.3), np.linspace(0.3, 1.0, 40)])
    out = np.array([est._filter(np.array([v, -v]))[0] for v in x])
    y = x.copy()
    for _ in range(2):
        y = lfilter([1 - e], [1, -e], y, zi=[e * x[0]])[0]
    np.testing.assert_allclose(out, y, rtol=1e-12)


def test_a_held_sample_under_the_filter_is_the_last_filtered_value():
    # a non-finite sample repeats the last filtered input: the output of the cascade then
    # moves only by the filter's own lag, as if the previous filtered value came in
    wf = 10.0
    model = EstimatorModel.single_mass(0.7, 1.3)
    ests = []
    for batch in BATCHES:
        est = PayloadEstimator(model, EstimatorConfig(DT, wf=wf), batch)
        for k in range(30):
            tk = k * DT
            bad = k == 20
            st = est.update(np.full(batch, math.nan if bad else 0.5 * tk ** 2),
                            np.full(batch, 0.02), tk)
        ests.append(st.estimate[0])
        assert st.skipped['non_finite'][0] == 1
    np.testing.assert_allclose(ests[0], ests[1], rtol=1e-9)


def test_default_wf_is_half_a_decade_above_the_frequency():
    np.testing.assert_allclose(default_wf(10.0), 10.0 * 10 ** 0.5, rtol=1e-15)
    with pytest.raises(ValueError, match='^omega_max: '):
        default_wf(0.0)


@pytest.fixture(scope='module')
def carbon():
    return load_platform('carbon_fibre')


def test_an_empty_estimator_mapping_gives_the_documented_defaults(carbon):
    # the thesis' sigma_m = 1e-3 kg and initial -2 kg (p. 110); flexarm's window of 100,
    # the relative rule at 15 %, 10 % of the largest denominator, no beam correction, the
    # single-mass model on the platform's beam, wf half a decade above the lightest
    # payload's natural frequency sqrt(c / (m l^2))
    est = estimator_from_config({}, carbon, DT)
    cfg = est.config
    assert (cfg.window, cfg.sigma_m, cfg.rule, cfg.rel_tol, cfg.den_fraction, cfg.beam_mass,
            cfg.initial, cfg.dt) == (100, 1e-3, 'relative', 0.15, 0.1, 0.0, -2.0, DT)
    link = carbon.link
    w_low = math.sqrt(link.stiffness / (carbon.payload.min * link.length ** 2))
    np.testing.assert_allclose(cfg.wf, 10 ** 0.5 * w_low, rtol=1e-12)
    assert est.model.name == 'single_mass'
    np.testing.assert_allclose(est.model.b_m[2], link.length ** 2, rtol=1e-15)
    np.testing.assert_allclose(est.model.b_g[2], -link.length ** 2 / link.stiffness,
                               rtol=1e-15)
    # a payload range given: the lightest of it
    est = estimator_from_config({}, carbon, DT, payload_range=(0.05, 0.3))
    w = math.sqrt(link.stiffness / (0.05 * link.length ** 2))
    np.testing.assert_allclose(est.config.wf, 10 ** 0.5 * w, rtol=1e-12)


def test_every_estimator_key_is_read(carbon):
    cfg = dict(model='two_mass', wf=None, window=7, sigma_m=2e-3, rule='printed',
               rel_tol=0.2, den_fraction=0.05, beam_correction=True)
    est = estimator_from_config(cfg, carbon, DT)
    c = est.config
    assert (c.wf, c.window, c.sigma_m, c.rule, c.rel_tol, c.den_fraction) == \
        (None, 7, 2e-3, 'printed', 0.2, 0.05)
    assert c.beam_mass == carbon.link.mass
    # two masses: the beam's mass split, half of it at mid-span (section 5.3.2)
    ref = EstimatorModel.two_mass(carbon.link.ei, carbon.link.length, carbon.link.mass / 2)
    assert est.model == ref and est.model.name == 'two_mass'
    est = estimator_from_config({'wf': 25}, carbon, DT)
    assert est.config.wf == 25.0 and isinstance(est.config.wf, float)


@pytest.mark.parametrize('cfg, key', [
    ({'model': 'three_mass'}, r'^estimator\.model: '),
    ({'windw': 10}, r'^estimator\.windw: unknown key'),
    ({'model': 'three_mass'}, r"must be 'single_mass' or 'two_mass', got 'three_mass'"),
    ({'window': 1}, r'^estimator\.window: '),
    ({'rule': 'loose'}, r'^estimator\.rule: '),
    ({'den_fraction': 1.0}, r'^estimator\.den_fraction: '),
])
def test_a_bad_estimator_mapping_is_refused_naming_the_key(carbon, cfg, key):
    with pytest.raises(ConfigError, match=key):
        estimator_from_config(cfg, carbon, DT)


@pytest.mark.parametrize('field, value, words', [
    ('dt', 0.0, r'^estimator\.dt: '),
    ('wf', -1.0, r'^estimator\.wf: '),
    ('window', 1, r'^estimator\.window: must be an integer >= 2, got 1'),
    ('window', 2.5, r'^estimator\.window: .*2\.5'),
    ('sigma_m', 0.0, r'^estimator\.sigma_m: '),
    ('rel_tol', 0.0, r'^estimator\.rel_tol: '),
    ('rule', 'loose', r"^estimator\.rule: must be 'relative' or 'printed', got 'loose'"),
    ('den_fraction', 1.0, r'^estimator\.den_fraction: must be in \[0, 1\), got 1\.0'),
    ('den_fraction', -0.1, r'^estimator\.den_fraction: '),
    ('beam_mass', -0.01, r'^estimator\.beam_mass: '),
    ('max_bridge', -1, r'^estimator\.max_bridge: must be an integer >= 0'),
    ('max_bridge', 2.5, r'^estimator\.max_bridge: must be an integer >= 0'),
])
def test_a_bad_estimator_setting_is_refused_naming_the_field_and_the_bound(field, value, words):
    with pytest.raises(ValueError, match=words):
        EstimatorConfig(**{'dt': DT, field: value})


def test_the_smallest_window_and_fraction_are_accepted():
    # the bounds themselves: a window of 2 estimates (a standard deviation needs two), a
    # fraction of 0 (skip only a zero denominator)
    cfg = EstimatorConfig(DT, window=2, den_fraction=0.0, beam_mass=0.0)
    assert (cfg.window, cfg.den_fraction) == (2, 0.0)


@pytest.mark.parametrize('batch', BATCHES)
def test_the_skip_counts_are_integers(batch):
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), EstimatorConfig(DT), batch)
    st = _quadratic_stream(est, 6, first=(math.nan, 0.0))
    for key, count in st.skipped.items():
        assert count.dtype.kind == 'i', key
    assert int(st.skipped['non_finite'][0]) == 1


def test_a_first_order_model_filters_with_one_stage():
    # (5.34): r = the highest power of s in N and D; a model of order 1 (N = theta_m,
    # D = G'), one first-order lag: against lfilter
    wf = 10.0
    e = math.exp(-wf * DT)
    model = EstimatorModel('custom', (1.0,), (0.0,), (0.0,), (0.0, 1.0))
    assert model.order == 1
    est = PayloadEstimator(model, EstimatorConfig(DT, wf=wf))
    x = np.concatenate([np.full(3, 0.2), np.linspace(0.2, 1.0, 30)])
    out = np.array([est._filter(np.array([v, v]))[0] for v in x])
    y = lfilter([1 - e], [1, -e], x, zi=[e * x[0]])[0]
    np.testing.assert_allclose(out, y, rtol=1e-12)


@pytest.mark.parametrize('batch', BATCHES)
def test_a_term_on_the_motor_angle_alone_is_kept(batch):
    # a model N = theta_m, D = G'' (no term mixes both): theta_m = 0.3 and G = a t^2 give
    # m = 0.3 / (2 a) exactly
    model = EstimatorModel('custom', (1.0,), (0.0,), (0.0,), (0.0, 0.0, 1.0))
    est = PayloadEstimator(model, EstimatorConfig(DT), batch)
    for k in range(20):
        st = est.update(np.full(batch, 0.3), np.full(batch, 0.25 * (k * DT) ** 2), k * DT)
    np.testing.assert_allclose(st.estimate, 0.3 / (2 * 0.25), rtol=1e-9)


def test_a_batch_of_two_runs_each_column_on_its_own():
    # the columns are independent arms: each equals its own batch-of-one run
    model = EstimatorModel.single_mass(0.7, 1.3)
    cfg = EstimatorConfig(DT, wf=10.0, window=5)
    pair = PayloadEstimator(model, cfg, 2)
    ones = [PayloadEstimator(model, cfg, 1) for _ in range(2)]
    for k in range(60):
        tk = k * DT
        th = np.array([0.5 * tk ** 2, 0.2 * tk ** 2])
        g = np.array([0.02, 0.05])
        sp = pair.update(th, g, tk)
        so = [o.update(th[i:i + 1], g[i:i + 1], tk) for i, o in enumerate(ones)]
    for i in range(2):
        np.testing.assert_allclose(sp.estimate[i], so[i].estimate[0], rtol=1e-9)
        np.testing.assert_allclose(sp.payload[i], so[i].payload[0], rtol=1e-9)
    assert sp.estimate[0] != pytest.approx(sp.estimate[1], rel=0.1)


def test_a_batch_of_one_takes_plain_scalars():
    model = EstimatorModel.single_mass(0.7, 1.3)
    a = PayloadEstimator(model, EstimatorConfig(DT))
    b = PayloadEstimator(model, EstimatorConfig(DT))
    for k in range(10):
        tk = k * DT
        sa = a.update(0.5 * tk ** 2, 0.02, tk)                 # 0-d inputs
        sb = b.update(np.array([0.5 * tk ** 2]), np.array([0.02]), tk)
    np.testing.assert_array_equal(sa.estimate, sb.estimate)


def test_integer_samples_are_read_as_the_numbers_they_are():
    # a batched estimator with its filter on, fed integers (a hand-made message): the same
    # estimates as the same values in floating point
    model = EstimatorModel.single_mass(0.7, 1.3)
    cfg = EstimatorConfig(DT, wf=10.0)
    a, b = PayloadEstimator(model, cfg, 2), PayloadEstimator(model, cfg, 2)
    for k in range(30):
        th, g = np.array([k * k, 2 * k * k]), np.array([3, 5])
        sa = a.update(th, g, k * DT)
        sb = b.update(th.astype(float), g.astype(float), k * DT)
    np.testing.assert_allclose(sa.estimate, sb.estimate, rtol=1e-12)
    assert np.all(np.isfinite(sb.estimate))


def test_an_estimator_is_one_arm_unless_a_batch_is_asked():
    # a node's estimator: its state arrays hold one arm
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), EstimatorConfig(DT))
    assert est.batch == 1
    st = est.update(0.0, 0.0, 0.0)
    assert st.estimate.shape == (1,) and st.skipped['warm_up'].shape == (1,)


@pytest.fixture(scope='module')
def carbon_record():
    """Measured motor angle and coupling torque of the adaptive carbon scenario's move."""
    from flexarm_core.scenario import load_scenario
    sc = load_scenario('adaptive_carbon')
    res, _ = sc.run()
    return sc, res.t, res.measured_theta_m[0], res.measured_g_coup[0]


def _payload_with_gap(record, start, n, stamped=True):
    """The accepted payload when samples ``start .. start + n - 1`` never arrive."""
    sc, t, th, g = record
    est = estimator_from_config({'wf': 10.0}, sc.platform, sc.sample_time)
    for k in range(len(t)):
        if not start <= k < start + n:
            st = est.update(th[k], g[k], t[k] if stamped else None)
    return float(st.payload[0]), est


@pytest.mark.parametrize('start', [200, 300])
def test_a_short_gap_mid_move_is_bridged_and_the_estimate_does_not_move(carbon_record, start):
    # the complete record's estimate is 2 % off the true 60.82 g (the method's own error);
    # a bridged gap of 10 or 30 samples (20, 60 ms) moves it by less than that error, where
    # the same samples skipped (no stamps: the filter and the differences take the next
    # sample for the missing one) move it by more (measured 2.4 % at sample 200, 10.8 % at
    # 300)
    full, _ = _payload_with_gap(carbon_record, 0, 0)
    own = abs(full / 0.06082 - 1)
    assert own < 0.03
    bridged, est = _payload_with_gap(carbon_record, start, 10)
    assert est.bridged == 10 and est.long_gaps == 0
    assert abs(bridged / full - 1) < own
    skipped, est = _payload_with_gap(carbon_record, start, 10, stamped=False)
    assert est.bridged == 0 and abs(skipped / full - 1) > 0.02
    # the longest gap bridged with the estimates kept: 30 samples (60 ms)
    bridged, est = _payload_with_gap(carbon_record, start, 30)
    assert est.bridged == 30 and est.long_gaps == 0
    assert abs(bridged / full - 1) < own


@pytest.mark.parametrize('n', [31, 50, 100])
def test_after_a_long_gap_no_estimate_is_taken_until_the_filter_forgot_it(carbon_record, n):
    # past max_bridge (30) missing samples the estimates are withheld for settle samples:
    # the first move gives no payload rather than one from the interpolated span (skipped,
    # 100 samples at sample 150 moved it by 18 %)
    payload, est = _payload_with_gap(carbon_record, 150, n)
    assert est.long_gaps == 1 and est.bridged == n
    assert math.isnan(payload)


@pytest.mark.parametrize('batch', BATCHES)
@pytest.mark.parametrize('wf', [None, 10.0])
def test_estimates_are_withheld_for_settle_samples_after_a_long_gap_then_taken(batch, wf):
    # a quadratic stream (every estimate exact, no denominator skipped) with 40 samples
    # missing from sample 30 (over max_bridge, 30): the samples fed by interpolation and
    # the settle samples after the gap give no estimate, each counted 'gap'; then they do
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), EstimatorConfig(DT, wf=wf),
                           batch)
    gap = range(30, 70)
    finite = []
    for k in range(70 + est.settle + 20):
        if k in gap:
            continue
        tk = k * DT
        st = est.update(np.full(batch, 0.5 * tk ** 2), np.full(batch, 0.02), tk)
        finite.append((k, bool(np.all(np.isfinite(st.estimate)))))
    withheld = [k for k, ok in finite if not ok and k >= 70]
    assert withheld == list(range(70, 70 + est.settle))
    assert all(ok for k, ok in finite if k >= 70 + est.settle)
    assert np.all(st.skipped['gap'] == 40 + est.settle)


def test_the_settle_time_is_where_the_filter_cascade_keeps_a_thousandth_of_its_memory():
    # (5.36)'s two first-order stages: the impulse response's tail beyond x = wf t is the
    # regularised upper incomplete gamma Q(2, x) (scipy); settle adds ceil(x / (wf T)) for
    # Q = 1e-3 to the unfiltered estimator's history
    from scipy.optimize import brentq
    from scipy.special import gammaincc
    x = brentq(lambda v: gammaincc(2, v) - 1e-3, 1.0, 50.0)
    model = EstimatorModel.single_mass(0.7, 1.3)
    bare = PayloadEstimator(model, EstimatorConfig(DT)).settle
    for wf in (10.0, 31.6, 100.0):
        est = PayloadEstimator(model, EstimatorConfig(DT, wf=wf))
        assert est.settle - bare == math.ceil(x / (wf * DT))
    # the two-mass model (5.33) filters with four stages: Q(4, x)
    x4 = brentq(lambda v: gammaincc(4, v) - 1e-3, 1.0, 50.0)
    two = EstimatorModel.two_mass(1.0, 0.7, 0.01)
    assert (PayloadEstimator(two, EstimatorConfig(DT, wf=10.0)).settle
            - PayloadEstimator(two, EstimatorConfig(DT)).settle) == math.ceil(x4 / (10 * DT))


def test_a_stamp_at_or_before_the_last_is_taken_as_the_next_sample():
    # a new run's clock (back to 0) or a repeated stamp bridges nothing
    est = PayloadEstimator(EstimatorModel.single_mass(0.7, 1.3), EstimatorConfig(DT))
    for tk in (0.0, DT, 2 * DT, 0.0, 0.0, DT):
        est.update(0.1, 0.02, tk)
    assert est.bridged == 0 and est.long_gaps == 0
