"""The command delay each loop tolerates, and the plant's rules that use it (no ROS)."""

from dataclasses import replace
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from flexarm_core.deadline import delay_margin, loop_growth
from flexarm_core.safety import CommandAge, DivergenceMonitor
from flexarm_core.scenario import load_scenario
from flexarm_core.simulation import digital_loop_matrix


def _exact_radius(sc, delay):
    """Spectral radius of the robust loop with ``delay`` samples of command delay, exactly.

    The loop matrix of :func:`digital_loop_matrix` (plant, PD memory, outer loop) with a
    delay line appended: the plant takes the command computed ``delay`` samples before.
    Built here from the matrix alone (the command row recovered from its rank-one part).
    """
    plant = sc.build_plant()
    ctrl = sc.build_controller(plant)
    mat = digital_loop_matrix(plant, ctrl)
    pd = ctrl.inner.config
    ad, bd = plant.discretize(pd.dt)
    n, size = plant.n_states, mat.shape[0]
    b = bd[:, 0]
    free = mat.copy()
    free[:n, :n] -= ad
    v = b @ free[:n] / (b @ b)                       # the command as a row of the state
    np.testing.assert_allclose(np.outer(b, v), free[:n], atol=1e-12 * np.abs(free).max())
    if delay == 0:
        return float(np.max(np.abs(np.linalg.eigvals(mat))))
    big = np.zeros((size + delay, size + delay))
    big[:size, :size] = mat
    big[:n, :size] -= np.outer(b, v)                 # the plant no longer gets v now ...
    big[:n, size + delay - 1] = b                    # ... but the oldest command in the line
    big[size, :size] = v                             # the newest command enters the line
    for i in range(1, delay):
        big[size + i, size + i - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(big))))


def test_the_robust_loops_delay_margin_is_where_the_exact_loop_matrix_turns_unstable():
    sc = load_scenario('config/scenarios/robust_carbon.yaml')
    exact = [_exact_radius(sc, d) for d in range(12)]
    stable = [r < 1.0 for r in exact]
    want = stable.index(False) - 1                   # the last delay before the first unstable
    assert all(stable[:want + 1])
    m = delay_margin(sc, d_max=11)
    assert m.samples == want
    # the power method's radius against the eigenvalues: its error is the ratio of the
    # dominant to the next mode over half the horizon, far below 1e-4 here
    for d in range(want + 2):
        assert m.radius[d] == pytest.approx(exact[d], abs=1e-4), d


def test_every_shipped_controller_tolerates_at_least_one_sample_of_delay():
    # the cross-process realtime case: the command for sample k applied from k + 1
    for name in ('robust_carbon', 'adaptive_carbon', 'wave_carbon', 'lqr_carbon',
                 'shaped_carbon', 'ch3_inversion_digital'):
        m = delay_margin(load_scenario(f'config/scenarios/{name}.yaml'), d_max=12)
        assert m.samples >= 1, m.describe()


def test_a_delay_past_the_margin_makes_the_simulated_loop_grow():
    sc = load_scenario('config/scenarios/adaptive_carbon.yaml')
    m = delay_margin(sc, d_max=15)
    ratio, _ = loop_growth(sc, [m.samples, m.samples + 1], horizon=20.0)
    assert ratio[0] <= 1.01 < ratio[1]


def test_a_delay_margin_refuses_a_bad_bound():
    sc = load_scenario('config/scenarios/robust_carbon.yaml')
    with pytest.raises(ValueError, match='d_max'):
        delay_margin(sc, d_max=-1)


@settings(max_examples=200, deadline=None)
@given(max_age=st.integers(0, 6),
       arrivals=st.lists(st.one_of(st.none(), st.integers(-3, 12)), min_size=1, max_size=200))
def test_the_age_rule_never_lets_an_older_command_drive_and_counts_every_sample(
        max_age, arrivals):
    rule = CommandAge(max_age)
    answered = None
    for k, lag in enumerate(arrivals):
        if lag is not None and k - lag >= 0:          # a command for sample k - lag arrives
            answered = k - lag if answered is None else max(answered, k - lag)
        ok = rule.decide(k, answered)
        if ok:
            assert 0 <= k - answered <= max_age
        else:
            assert answered is None or not 0 <= k - answered <= max_age
    assert sum(rule.counts.values()) == len(arrivals)
    assert rule.oldest_applied <= max_age


def test_the_age_rule_refuses_a_negative_limit_naming_it():
    with pytest.raises(ValueError, match='max_command_age'):
        CommandAge(-1)


def _limits(sc):
    return sc.platform.safety_limits()


def test_a_growing_swing_trips_on_its_amplitude_before_its_deflection_reaches_the_limit():
    sc = load_scenario('config/scenarios/adaptive_carbon.yaml')
    lim = _limits(sc)
    dt, w = 0.002, sc.platform.omega0(sc.payload)
    mon = DivergenceMonitor(lim, dt, omega=w)
    plain = DivergenceMonitor(lim, dt)
    t = np.arange(0.0, 20.0, dt)
    amp = 0.05 * np.exp(0.2 * t)                      # a swing growing 22 % a second
    defl = amp * np.sin(w * t)
    k_amp = next(k for k in range(len(t)) if mon.update(0.0, float(defl[k]), False))
    k_plain = next(k for k in range(len(t)) if plain.update(0.0, float(defl[k]), False))
    assert 'amplitude' in mon.tripped
    # the amplitude check trips when the envelope crosses the limit, within its error: the
    # rate of a growing swing carries a sigma/omega share of the in-phase part (relative
    # error up to sigma/omega), read half the 20 ms difference late; the plain one trips
    # later, at a peak of the deflection itself
    sigma, span = 0.2, DivergenceMonitor.SPAN
    lag = math.log(1.0 + sigma / w) / sigma / dt + span / 2
    k_env = int(np.argmax(amp > lim.deflection))
    assert abs(k_amp - k_env) <= lag
    assert k_plain > k_amp


def test_the_motor_speed_limit_is_half_the_no_load_speed_and_trips_a_runaway():
    sc = load_scenario('config/scenarios/adaptive_carbon.yaml')
    act = sc.platform.actuator
    lim = _limits(sc)
    assert lim.motor_speed == pytest.approx(0.5 * act.km * act.v_max / (act.nu * act.nr))
    dt = 0.002
    mon = DivergenceMonitor(lim, dt)
    speed = 1.2 * lim.motor_speed
    k = next(k for k in range(1000) if mon.update(speed * k * dt, 0.0, False))
    assert 'motor speed' in mon.tripped and k <= DivergenceMonitor.SPAN + 1


def test_a_tip_that_leaves_its_reference_trips_but_a_lag_within_the_window_does_not():
    sc = load_scenario('config/scenarios/adaptive_carbon.yaml')
    lim = _limits(sc)
    dt = 0.002
    # the reference moves 1 rad in 1 s; the tip follows 1 s late (a long shaper): no trip
    mon = DivergenceMonitor(lim, dt)
    t = np.arange(0.0, 4.0, dt)
    ref = np.clip(t - 0.5, 0.0, 1.0)
    tip = np.clip(t - 1.5, 0.0, 1.0)
    assert not any(mon.update(float(x), 0.0, False, float(r)) for x, r in zip(tip, ref))
    # at rest with the reference at 0, a drift beyond the limit trips
    mon = DivergenceMonitor(lim, dt)
    drift = np.linspace(0.0, 2 * lim.tracking_error, 1000)
    k = next(k for k, x in enumerate(drift) if mon.update(float(x), 0.0, False, 0.0))
    assert 'reference' in mon.tripped
    assert drift[k] == pytest.approx(lim.tracking_error, abs=drift[1] - drift[0] + 1e-12)


@pytest.mark.parametrize('name', ['default', 'robust_carbon', 'adaptive_carbon',
                                  'wave_carbon', 'lqr_carbon', 'shaped_carbon',
                                  'ch3_inversion_digital', 'identify_carbon'])
def test_no_shipped_manoeuvre_trips_the_new_limits(name):
    sc = load_scenario(f'config/scenarios/{name}.yaml')
    res, _ = sc.run()
    lim = _limits(sc)
    c = sc.platform.link.stiffness
    mon = DivergenceMonitor(lim, sc.sample_time, sc.platform.omega0(sc.payload))
    th_m, g = res.measured_theta_m[0], res.measured_g_coup[0]
    sat = np.abs(res.requested[0]) > sc.platform.actuator.v_max
    for k in range(len(res.t)):
        tripped = mon.update(float(th_m[k]), float(g[k] / c), bool(sat[k]),
                             float(res.reference[k, 0]))
        assert not tripped, (name, res.t[k], tripped)
    assert math.isfinite(lim.motor_speed)


def test_a_platform_refuses_a_negative_speed_limit_naming_it():
    sc = load_scenario('config/scenarios/default.yaml')
    with pytest.raises(ValueError, match='limits.motor_speed'):
        replace(sc.platform.limits, motor_speed=-1.0)
