"""Tests that catch the mutants a mutation run left alive (issue #24), each from outside.

Every expected value here is written from the rule's definition (the guard's both signs,
the first sample inside the band, a delay that rounds and truncates differently, the
thesis' (4.18b) at a point only it decides, a filter that starts at rest), never read
back from the code.
"""

import math

import numpy as np
import pytest

from flexarm_core.control.base import Measurement
from flexarm_core.control.robust import routh_conditions
from flexarm_core.metrics import (max_tracking_error, overshoot, residual_vibration,
                                  settling_time, steady_state_error)
from flexarm_core.safety import CommandGuard, safe_command
from flexarm_core.scenario import load_scenario
from flexarm_core.shaping import Shaper


def test_the_plant_side_guard_saturates_both_signs_and_turns_every_non_finite_into_0_v():
    v = [5.0, -5.0, 1.5, -1.5, math.inf, -math.inf, math.nan, 2.0, -2.0]
    np.testing.assert_array_equal(safe_command(v, 2.0),
                                  [2.0, -2.0, 1.5, -1.5, 0.0, 0.0, 0.0, 2.0, -2.0])
    g = CommandGuard(2.0)
    assert [g.apply(x) for x in (5.0, -5.0, math.inf, -math.inf)] == [2.0, -2.0, 0.0, 0.0]
    assert g.saturated == 2 and g.non_finite == 2


def test_settling_time_is_the_first_sample_from_which_the_tip_stays_in_the_band():
    dt = 0.01
    t = np.arange(0, 3.0, dt)
    # a ramp from 0 to the target 1 in 0.995 s: 2.5 % off at sample 97, 1.5 % at 98
    y = np.minimum(t / 0.995, 1.0)
    assert settling_time(t, y, 1.0, 0.0) == t[98]
    # a move of -3 rad from 2 rad, with one excursion out of the band at sample 150
    z = 2.0 - 3.0 * np.minimum(t / 0.995, 1.0)
    z[150] = -1.0 + 0.07                                # 2.3 % of the move: outside
    assert settling_time(t, z, -1.0, 2.0) == t[151]
    # batched: one row per run, each its own time
    slow = np.minimum(t / 1.99, 1.0)                   # 2.01 % off at 195, 1.5 % at 196
    both = settling_time(t, np.stack([y, slow]), 1.0, 0.0)
    np.testing.assert_array_equal(both, [t[98], t[196]])


def test_the_metrics_of_a_batch_are_the_metrics_of_each_run():
    t = np.arange(0, 2.0, 0.001)
    start, target = 0.5, -0.25                          # a move of -0.75 rad
    runs = np.stack([target + 0.1 * np.exp(-3 * t) * np.cos(20 * t),
                     target - 0.03 * np.exp(-t) * np.sin(7 * t) - 0.01])
    over = overshoot(runs, target, start)
    # past the target in the direction of the move (downwards), as a fraction of 0.75
    for b in range(2):
        assert over[b] == pytest.approx(max(0.0, np.max(target - runs[b])) / 0.75)
        assert over[b] == overshoot(runs[b], target, start)
    np.testing.assert_allclose(steady_state_error(runs, target),
                               [target - runs[b, -100:].mean() for b in range(2)])
    res = residual_vibration(t, runs, 1.0)
    for b in range(2):
        seg = runs[b, t >= 1.0]
        assert res[b] == pytest.approx(0.5 * (seg.max() - seg.min()))
    ref = np.full_like(t, target)
    np.testing.assert_allclose(max_tracking_error(ref, runs), np.max(np.abs(runs - target), 1))


def test_a_shaper_delay_is_rounded_to_the_nearest_sample_not_truncated():
    dt = 0.01
    # the second impulse at 2.6 samples: rounded to 3 (truncation would give 2)
    s = Shaper('zv', np.array([0.5, 0.5]), np.array([0.0, 2.6 * dt]), 1.0, 0.0)
    u = np.r_[np.zeros(1), np.ones(9)]                  # a unit step at sample 1
    out = s.shape(u, dt)
    # half the step at sample 1, the other half 3 samples later, at sample 4
    np.testing.assert_array_equal(out, [0, 0.5, 0.5, 0.5, 1, 1, 1, 1, 1, 1])


def test_4_18b_mu_below_beta_over_a_is_decided_as_printed():
    w0 = 10.0
    # beta / a = 1.5: mu = 0.8 satisfies (4.18b) (a reversed a / beta = 0.67 would not)
    assert routh_conditions(0.02, 0.03, 0.8, w0)['(4.18b) mu < beta/a']
    # beta / a = 0.8: mu = 0.9 < 1 meets (4.18a) but not (4.18b)
    cond = routh_conditions(0.025, 0.02, 0.9, w0)
    assert cond['(4.18a) mu < 1'] and not cond['(4.18b) mu < beta/a']


def test_the_adaptive_derivative_filter_starts_at_the_arms_rest_wherever_it_is():
    sc = load_scenario('config/scenarios/adaptive_carbon.yaml')
    ctrl = sc.build_controller()
    ctrl.estimator = None
    ctrl.reset(1)
    # at rest at 0.7 rad, the reference there: no error and no speed, so theta_rm = 0.7
    for _ in range(3):
        meas = Measurement(t=0.0, theta_m=np.array([0.7]), g_coup=np.array([0.0]))
        rm = ctrl.motor_reference(meas, np.array([0.7, 0, 0, 0, 0]))
        assert rm[0] == pytest.approx(0.7, abs=1e-12)


def test_the_hac_covariance_is_newey_west_with_bartlett_weights_1_minus_l_over_l_plus_1():
    from flexarm_core.identification import hac_regression
    rng = np.random.default_rng(7)
    n, lags = 400, 3
    x = rng.normal(size=(n, 1))
    e = np.zeros(n)
    for k in range(1, n):                               # AR(1) errors: autocorrelated
        e[k] = 0.6 * e[k - 1] + rng.normal()
    y = 2.0 * x[:, 0] + e
    beta, cov, _ = hac_regression(x, y, lags)
    # Newey & West (1987) for one regressor, from the paper's definition: residuals of the
    # least-squares fit, S = sum u_t^2 + 2 sum_l (1 - l / (L + 1)) sum_t u_t u_(t-l)
    b = float(x[:, 0] @ y / (x[:, 0] @ x[:, 0]))
    u = x[:, 0] * (y - b * x[:, 0])
    s = float(u @ u)
    for lag in range(1, lags + 1):
        s += 2.0 * (1.0 - lag / (lags + 1.0)) * float(u[lag:] @ u[:-lag])
    var = s / float(x[:, 0] @ x[:, 0]) ** 2
    assert beta[0] == pytest.approx(b, rel=1e-12)
    assert cov[0, 0] == pytest.approx(var, rel=1e-9)


def test_motor_energy_is_the_rectangle_rule_of_the_held_command_over_every_sample():
    from flexarm_core.metrics import motor_energy
    dt, n = 0.002, 500
    t = np.arange(n) * dt
    # |Km V w| constant: each of the n samples holds it for dt (the last one too)
    assert motor_energy(t, np.full(n, 2.0), np.full(n, -3.0), 0.5) == pytest.approx(
        0.5 * 2.0 * 3.0 * n * dt, rel=1e-12)
    # a batch of two runs, signs that cancel in a plain integral count here
    v = np.stack([np.full(n, -2.0), np.where(np.arange(n) < n // 2, 1.0, -1.0)])
    np.testing.assert_allclose(motor_energy(t, v, np.ones((2, n)), 1.0),
                               [2.0 * n * dt, 1.0 * n * dt], rtol=1e-12)
    assert motor_energy(np.array([0.0]), np.array([5.0]), np.array([5.0]), 1.0) == 0.0


def test_the_metric_edge_cases_have_their_defined_values():
    t = np.arange(0, 1.0, 0.01)
    y = np.sin(t)
    # no move: no overshoot, for a run and a batch
    assert overshoot(y, 0.3, 0.3) == 0.0
    np.testing.assert_array_equal(overshoot(np.stack([y, y]), 0.3, 0.3), [0.0, 0.0])
    # a run inside the band from the start settles at t[0]
    assert settling_time(t, np.full_like(t, 1.005), 1.0, 0.0) == t[0]
    # the band is a parameter: 0.92 t / 0.5 passes 0.9 (10 % of the move) at 0.489 s, the
    # sample at 0.49 s; the last 8 % come after 0.9 s, inside the 2 % band from 0.91 s
    z = np.minimum(t / 0.5, 1.0) * 0.92 + 0.08 * (t > 0.905)
    assert settling_time(t, z, 1.0, 0.0, band=0.1) == t[49]
    assert settling_time(t, z, 1.0, 0.0) == t[91]
    # fewer than two samples after the reference ends: no residual vibration
    assert residual_vibration(t, y, 0.995) == 0.0
    np.testing.assert_array_equal(residual_vibration(t, np.stack([y, y]), 2.0), [0.0, 0.0])
    assert residual_vibration(t, y, 0.98) == pytest.approx(0.5 * (y[-2:].max() - y[-2:].min()))
    from flexarm_core.metrics import to_jsonable
    assert to_jsonable({'a': np.array([1.0, np.inf]), 'b': np.float64(2.5)}) == \
        {'a': [1.0, None], 'b': 2.5}


def test_each_metric_gives_a_scalar_for_a_run_and_one_value_per_run_for_a_batch():
    # shapes checked as shapes: [0, 0] == 0.0 broadcasts, so a batch that came back as one
    # scalar passed the value checks (mutants of the ndim tests and the zero-move branch)
    from flexarm_core.metrics import motor_energy, peak_voltage
    t = np.arange(0, 1.0, 0.01)
    y = np.sin(3 * t)
    batch = np.stack([y, 0.5 * y, -y])
    cases = {
        'overshoot': lambda th: overshoot(th, 0.8, 0.0),
        'overshoot, no move': lambda th: overshoot(th, 0.3, 0.3),
        'settling_time': lambda th: settling_time(t, th, 0.8, 0.0),
        'steady_state_error': lambda th: steady_state_error(th, 0.8),
        'residual_vibration': lambda th: residual_vibration(t, th, 0.5),
        'residual_vibration, none after': lambda th: residual_vibration(t, th, 2.0),
        'max_tracking_error': lambda th: max_tracking_error(np.zeros_like(th), th),
        'peak_voltage': peak_voltage,
        'energy': lambda th: motor_energy(t, th, np.ones_like(th), 1.0),
    }
    for name, f in cases.items():
        assert np.shape(f(y)) == (), name
        assert np.shape(f(batch)) == (3,), name
    assert residual_vibration(t, y, 2.0) == 0.0
    np.testing.assert_array_equal(overshoot(batch, 0.3, 0.3), np.zeros(3))
    np.testing.assert_array_equal(peak_voltage(batch), np.max(np.abs(y)) * np.array(
        [1.0, 0.5, 1.0]))
    assert max_tracking_error(np.zeros_like(y), y) == np.max(np.abs(y))


def test_the_settling_band_is_a_fraction_of_the_move_from_wherever_it_starts():
    t = np.arange(7.0)
    # from 2 to 0.5 (a move of -1.5): the 2 % band is 0.03 wide; 0.54 is outside, 0.52 in
    y = np.array([2.0, 1.0, 0.6, 0.54, 0.52, 0.5, 0.5])
    assert settling_time(t, y, 0.5, 2.0) == t[4]
    # a sample exactly on the band's edge is inside (|e| <= band x move); 0.25 is exact
    z = np.array([0.0, 1.25, 1.0, 1.0])
    assert settling_time(t[:4], z, 1.0, 0.0, band=0.25) == t[1]
    # no move: the band is (numerically) zero wide: 0.01 off is outside, 1e-14 is inside
    w = np.array([0.0, 0.01, 0.0, 1e-14, 0.0])
    assert settling_time(t[:5], w, 0.0, 0.0) == t[2]


def test_an_undershooting_run_has_no_overshoot():
    y = np.linspace(0.0, 5.0, 50)                   # stops half way to 10
    assert overshoot(y, 10.0, 0.0) == 0.0
    assert overshoot(-y, -10.0, 0.0) == 0.0


def test_the_steady_state_error_of_a_short_run_is_its_last_sample():
    # 5 % of 5 samples rounds to none: the last sample alone (at least one)
    assert steady_state_error(np.array([0.0, 1.0, 2.0, 3.0, 4.5]), 4.0) == -0.5


def test_the_last_sample_of_the_energy_holds_for_the_interval_before_it():
    from flexarm_core.metrics import motor_energy, to_jsonable
    t = np.array([0.0, 0.5, 1.0])                   # three samples of 0.5 s each
    assert motor_energy(t, np.ones(3), np.ones(3), 1.0) == 1.5
    assert motor_energy(t + 7.0, np.ones(3), np.ones(3), 1.0) == 1.5
    assert motor_energy(t[:2], np.ones(2), np.ones(2), 1.0) == 1.0     # two samples: 2 x 0.5
    assert to_jsonable({'a': np.array([]), 'b': np.array([1.0, 2.0]), 'c': np.array([3.0])}) \
        == {'a': [], 'b': [1.0, 2.0], 'c': 3.0}


# --- the divergence monitor's saturation, deflection and tracking windows (cosmic-ray
# survivors of safety.py) -------------------------------------------------------------------

def _monitor_limits():
    return load_scenario('config/scenarios/adaptive_carbon.yaml').platform.safety_limits()


def test_a_saturated_command_trips_at_the_first_sample_past_the_saturation_time():
    from flexarm_core.safety import DivergenceMonitor
    lim = _monitor_limits()
    dt = 0.002
    n = math.floor(lim.saturation_time / dt + 1e-9) + 1    # 0.5 s: the 251st sample
    mon = DivergenceMonitor(lim, dt)
    k = next(k for k in range(1, 2 * n) if mon.update(0.0, 0.0, True))
    assert k == n and 'saturated' in mon.tripped
    # one unsaturated sample starts the count again
    mon = DivergenceMonitor(lim, dt)
    for _ in range(n - 1):
        assert not mon.update(0.0, 0.0, True)
    assert not mon.update(0.0, 0.0, False)
    assert not any(mon.update(0.0, 0.0, True) for _ in range(n - 1))
    assert mon.update(0.0, 0.0, True)


def test_a_deflection_at_the_limit_is_no_trip_and_one_past_it_is():
    from flexarm_core.safety import DivergenceMonitor
    lim = _monitor_limits()
    mon = DivergenceMonitor(lim, 0.002)
    assert not mon.update(0.0, lim.deflection, False)
    assert not mon.update(0.0, -lim.deflection, False)
    assert 'beam deflection' in mon.update(0.0, lim.deflection * (1 + 1e-9), False)


def test_the_tracking_window_trips_when_the_references_range_over_2_s_leaves_the_tip():
    # the tip held at 0 while the reference ramps 0 -> 1 rad in 1 s and holds: the monitor
    # compares the tip with the reference's range over the last 2 s (1000 samples), so it
    # trips at the first sample whose window minimum is over the tracking limit, found
    # here by brute force over the window
    from flexarm_core.safety import DivergenceMonitor
    lim = _monitor_limits()
    dt = 0.002
    span = round(2.0 / dt)          # the documented window: 2 s, past ZVD's 1.93 s
    ref = np.clip(np.arange(3000) * dt, 0.0, 1.0)
    want = next(k for k in range(len(ref))
                if ref[max(0, k - span + 1):k + 1].min() > lim.tracking_error)
    mon = DivergenceMonitor(lim, dt)
    k = next(k for k in range(len(ref)) if mon.update(0.0, 0.0, False, float(ref[k])))
    assert k == want and 'reference' in mon.tripped
    # a tip above the window's maximum trips the same way (the reference back at 0)
    mon = DivergenceMonitor(lim, dt)
    assert not mon.update(lim.tracking_error, 0.0, False, 0.0)
    assert mon.update(lim.tracking_error * (1 + 1e-6), 0.0, False, 0.0)


# survivors of the session-13 partial cosmic-ray run on safety.py, each rule written from its
# docstring ------------------------------------------------------------------------------

def _limits(**kw):
    from flexarm_core.platforms import SafetyLimits
    return SafetyLimits(**kw)


def test_the_guard_counts_each_cause_once_and_names_the_fault_in_force():
    g = CommandGuard(0.5)
    seq = [None, 0.7, -0.7, 0.2, math.nan, -0.5, math.inf]
    out = [g.apply(x) for x in seq]
    # None is no command (0 V, not counted as applied); 0.7 and -0.7 saturate to +-0.5 on
    # a 0.5 V motor (the sign of the request, not of the bound); -0.5 is within the range
    assert out == [0.0, 0.5, -0.5, 0.2, 0.0, -0.5, 0.0]
    g.watchdog_fault(0.5)
    assert g.level == 'warn' and 'no command within 0.5 s' in g.fault
    g.refuse_multiple(['/a', '/b'])
    assert g.level == 'error' and g.fault.endswith('/a, /b')
    assert g.counters() == {'applied': 4, 'saturated': 2, 'non_finite': 2, 'watchdog': 1,
                            'refused_multiple_publishers': 1}
    assert g.apply(0.1) == 0.1 and g.level == 'ok' and g.counters()['applied'] == 5


def test_a_fresh_guard_has_counted_nothing():
    assert set(CommandGuard(2.0).counters().values()) == {0}
    assert CommandGuard(2.0).level == 'ok'


def test_hold_last_counts_every_held_vector_and_scalar_sample():
    from flexarm_core.safety import HoldLast
    h = HoldLast()
    assert h.values('js', [1.0, math.nan]) is None          # none good yet: skipped
    assert h.values('js', [1.0, 2.0]) == [1.0, 2.0]
    assert h.values('js', [math.inf, 2.0]) == [1.0, 2.0]
    assert h.values('js', [3.0, 2e6]) == [1.0, 2.0]         # beyond INPUT_BOUND
    assert h.value('u', math.nan) is None
    assert h.value('u', 0.25) == 0.25 and h.value('u', -math.inf) == 0.25
    assert h.held == {'js': 3, 'u': 2}


def test_motor_angle_and_speed_exactly_at_their_limits_do_not_trip_and_past_them_do():
    from flexarm_core.safety import DivergenceMonitor
    # dt = 0.5 s keeps every difference binary-exact: 1 rad over 0.5 s is exactly 2 rad/s
    lim = _limits(motor_angle=1.0, motor_speed=2.0)
    mon = DivergenceMonitor(lim, 0.5)
    assert not mon.update(0.0, 0.0, False)
    assert not mon.update(1.0, 0.0, False)            # angle and speed at their limits
    assert not mon.update(-1.0, 0.0, False)           # -1 rad/s over the 1 s span
    mon = DivergenceMonitor(lim, 0.5)
    mon.update(0.0, 0.0, False)
    assert 'motor angle 1.1 rad beyond the limit 1 rad' in mon.update(1.1, 0.0, False)
    mon = DivergenceMonitor(_limits(motor_speed=2.0), 0.5)
    mon.update(0.0, 0.0, False)
    assert not mon.update(1.0, 0.0, False)
    # 2.2 rad over the 1 s span of three samples (a floor division would read 2)
    assert 'motor speed 2.2 rad/s beyond the limit 2 rad/s' in mon.update(2.2, 0.0, False)


def test_a_speed_limit_of_0_checks_no_speed_and_a_small_one_is_checked_from_the_first_sample():
    from flexarm_core.safety import DivergenceMonitor
    mon = DivergenceMonitor(_limits(motor_speed=0.0), 0.002)
    assert not any(mon.update(0.01 * k, 0.0, False) for k in range(200))   # 5 rad/s
    mon = DivergenceMonitor(_limits(motor_speed=0.5), 0.002)
    assert not mon.update(0.0, 0.0, False)            # one sample: no speed yet
    assert 'motor speed 0.6 rad/s' in mon.update(0.6 * 0.002, 0.0, False)


def test_a_deflection_trip_without_omega_names_the_deflection_itself():
    from flexarm_core.safety import DivergenceMonitor
    mon = DivergenceMonitor(_limits(deflection=0.5), 0.002)
    assert mon.update(0.0, -0.6, False).startswith(
        'divergence: beam deflection 0.6 rad beyond the limit 0.5 rad')


def test_the_amplitude_check_trips_at_45_degrees_where_neither_deflection_nor_rate_would():
    # a free swing delta = A sin(w t) seen at 45 degrees of phase: delta and delta'/w are both
    # 0.71 A, under the limit, while the amplitude is A, over it.  The estimate uses the
    # central value and the rate of the last SPAN = 10 samples (20 ms at 500 Hz), so it reads
    # A cos(w h) and A sinc(w h) with h = 10 ms: within 0.3 % of A at w = 7.3 rad/s
    from flexarm_core.safety import DivergenceMonitor
    w, dt, lim = 7.3, 0.002, _limits(deflection=0.5)
    a = 1.01 * lim.deflection
    t0 = math.pi / 4 / w                              # the 11th sample at 45 degrees
    samples = [a * math.sin(w * (t0 - (10 - k) * dt)) for k in range(11)]
    mon = DivergenceMonitor(lim, dt, omega=w)
    trips = [mon.update(0.0, d, False) for d in samples]
    assert not any(trips[:10])                        # no rate before a full span
    assert 'amplitude' in trips[10]
    # the same swing at 0.99 of the limit runs for five periods without a trip
    mon = DivergenceMonitor(lim, dt, omega=w)
    n = int(5 * 2 * math.pi / w / dt)
    assert not any(mon.update(0.0, 0.99 * lim.deflection * math.sin(w * k * dt), False)
                   for k in range(n))


def test_the_tracking_trip_names_the_tip_and_its_distance():
    from flexarm_core.safety import DivergenceMonitor
    mon = DivergenceMonitor(_limits(tracking_error=0.5), 0.002)
    # motor 0.9 rad, deflection 0.2 rad: the tip is at 0.7 rad, 0.7 rad from a reference at 0
    got = mon.update(0.9, 0.2, False, 0.0)
    assert 'tip 0.7 rad 0.7 rad away from the reference' in got
    mon = DivergenceMonitor(_limits(tracking_error=0.5), 0.002)
    assert not mon.update(3.0, 0.0, False, None)      # no reference: nothing to track


def test_a_reset_starts_the_saturation_count_again():
    from flexarm_core.safety import DivergenceMonitor
    dt = 0.002
    mon = DivergenceMonitor(_limits(saturation_time=0.5), dt)
    assert not any(mon.update(0.0, 0.0, True) for _ in range(200))       # 0.4 s
    assert mon.update(3.0 * math.pi, 0.0, True)       # a motor-angle trip
    mon.reset()
    assert not mon.tripped
    n = math.floor(0.5 / dt + 1e-9) + 1               # the 251st saturated sample trips
    assert [k for k in range(1, 2 * n) if mon.update(0.0, 0.0, True)][0] == n


def test_the_age_rule_counts_each_cause_and_the_oldest_command_applied():
    from flexarm_core.safety import CommandAge
    rule = CommandAge(2, window=4)
    got = [rule.decide(k, a) for k, a in [(0, None), (1, 1), (2, 1), (3, 1), (4, 1),
                                          (5, 6)]]
    assert got == [False, True, True, True, False, False]
    assert rule.counts == {'fresh': 1, 'late': 2, 'stale': 1, 'missing': 1, 'future': 1}
    assert rule.oldest_applied == 2
    rule.record('fresh')                              # no age given: age 0
    assert rule.oldest_applied == 2
    fresh = CommandAge(2)
    assert fresh.oldest_applied == 0                  # nothing applied yet
    fresh.record('fresh')
    assert fresh.oldest_applied == 0


def test_the_bad_fraction_is_over_the_last_window_samples_only():
    from flexarm_core.safety import CommandAge
    rule = CommandAge(0, window=4)
    assert rule.bad_fraction() == 0.0                 # nothing yet
    for cause in ('stale', 'fresh', 'fresh', 'missing'):
        rule.record(cause)
    assert rule.bad_fraction() == 2 / 4
    rule.record('fresh')                              # the first 'stale' leaves the window
    assert rule.bad_fraction() == 1 / 4
    rule.record('future')
    assert rule.bad_fraction() == 2 / 4
    one = CommandAge(0, window=1)
    one.record('stale')
    one.record('fresh')
    assert one.bad_fraction() == 0.0
    # the default window is 500 samples (1 s at 500 Hz)
    rule = CommandAge(0)
    for _ in range(1000):
        rule.record('stale')
    for _ in range(499):
        rule.record('fresh')
    assert rule.bad_fraction() == 1 / 500


@pytest.mark.parametrize('window', [0, -1, 2.5, True])
def test_the_age_rule_refuses_a_window_that_is_not_a_positive_integer(window):
    from flexarm_core.safety import CommandAge
    with pytest.raises(ValueError, match='window: must be an integer >= 1'):
        CommandAge(3, window=window)


def test_the_reference_range_is_the_min_and_max_over_exactly_the_last_2_s():
    # a random reference and tip: the monitor's distance against the window's min and max
    # found by brute force over the last round(2 s / dt) samples
    from flexarm_core.safety import DivergenceMonitor
    rng = np.random.default_rng(7)
    dt = 0.01                                         # a 200-sample window
    span = round(2.0 / dt)          # the documented window: 2 s, past ZVD's 1.93 s
    ref = np.cumsum(rng.normal(0.0, 0.01, 1500))
    ref[600:700] = ref[599]                           # ties in the window
    ref[900:1200] = ref[899] + np.linspace(0.0, 3.0, 300)    # a ramp up, then down: the
    ref[1200:] = ref[1199] - np.linspace(0.0, 3.0, 300)      # oldest sample is the min, max
    tip = ref + rng.normal(0.0, 0.3, ref.size)
    mon = DivergenceMonitor(_limits(tracking_error=1e3), dt)
    for k in range(ref.size):
        assert not mon.update(float(tip[k]), 0.0, False, float(ref[k]))
        w = ref[max(0, k - span + 1):k + 1]
        assert mon.distance == max(w.min() - tip[k], tip[k] - w.max(), 0.0), k
    assert not mon.update(0.0, 0.0, False, None) and mon.distance == 0.0


def test_the_input_bound_is_1e6_inclusive_and_a_new_monitor_is_0_from_any_reference():
    # the documented bound: |x| <= 1e6 is a value, anything beyond it garbage
    from flexarm_core.safety import DivergenceMonitor, HoldLast, INPUT_BOUND
    assert INPUT_BOUND == 1e6
    h = HoldLast()
    assert h.good(1e6) and h.good(-1e6) and h.good(999999.5)
    assert not h.good(1e6 + 0.5) and not h.good(-1e6 - 0.5)
    assert DivergenceMonitor(_limits(), 0.002).distance == 0.0
