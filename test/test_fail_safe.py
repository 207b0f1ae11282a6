"""Fail safe under bad input: no controller or estimator state is ever poisoned, no node dies.

The rule (flexarm_core.safety.HoldLast, used by every node for every input value): a value
that cannot be read, is not finite or is beyond INPUT_BOUND is replaced by the last good
value of that input; the sample completes with the input frozen.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from flexarm_core.control.base import Measurement
from flexarm_core.safety import HoldLast, INPUT_BOUND
from flexarm_core.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SC = ROOT / 'config' / 'scenarios'
# one scenario per controller type of the registry (adaptive with its own estimator)
CASES = {'motor_pd': ('default.yaml', []), 'open_loop': ('ch3_inversion_digital.yaml', []),
         'robust': ('robust_carbon.yaml', []), 'wave': ('wave_carbon.yaml', []),
         'adaptive': ('adaptive_carbon.yaml', []), 'shaped': ('shaped_carbon.yaml', []),
         'lqr': ('lqr_carbon.yaml', []),
         'pid': ('robust_carbon.yaml', ['controller={type: pid, a: 0.02, kp: -0.7963, '
                                        'kv: 0.07447, ki: 0.0, compensate_coupling: true, '
                                        'km: thesis}'])}
BAD = [math.nan, math.inf, -math.inf, 1e300]


def _commands(sc, theta_m, g, ref):
    ctrl = sc.build_controller()
    ctrl.reset(1)
    out = []
    for k in range(len(theta_m)):
        meas = Measurement(t=k * sc.sample_time, theta_m=np.array([theta_m[k]]),
                           g_coup=np.array([g[k]]))
        out.append(float(ctrl.command(meas, ref[k])[0]))
    return np.array(out)


@pytest.mark.parametrize('kind', sorted(CASES))
def test_a_held_bad_coupling_torque_leaves_every_controller_finite_and_unpoisoned(kind):
    name, overrides = CASES[kind]
    sc = load_scenario(SC / name, overrides + ['duration=0.6'])
    res, _ = sc.run()
    theta_m, g, ref = res.measured_theta_m[0], res.measured_g_coup[0].copy(), res.reference
    k = 150                                       # mid-manoeuvre (t0 = 0.1 s)
    hold = HoldLast()
    fed = np.array([hold.value('g', x) for x in
                    np.concatenate([g[:k], [BAD[0]], g[k + 1:]])])
    expected = g.copy()
    expected[k] = g[k - 1]                        # the rule: the last good value, once
    np.testing.assert_array_equal(fed, expected)
    assert hold.held == {'g': 1}
    held = _commands(sc, theta_m, fed, ref)
    assert np.all(np.isfinite(held))
    np.testing.assert_array_equal(held, _commands(sc, theta_m, expected, ref))


def test_without_the_hold_one_nan_poisons_a_controller_with_state():
    # what the rule prevents (the test above would fail without it): the robust loop's
    # filter state keeps the NaN for ever
    sc = load_scenario(SC / 'robust_carbon.yaml', ['duration=0.6'])
    res, _ = sc.run()
    g = res.measured_g_coup[0].copy()
    g[150] = math.nan
    out = _commands(sc, res.measured_theta_m[0], g, res.reference)
    assert np.all(np.isnan(out[151:]))


@pytest.mark.parametrize('bad', BAD)
def test_hold_last_replaces_each_kind_of_bad_value_and_skips_before_any_good_one(bad):
    h = HoldLast()
    assert h.value('x', bad) is None              # nothing to hold yet: the sample is skipped
    assert h.value('x', 0.25) == 0.25
    assert h.value('x', bad) == 0.25
    assert h.value('x', -INPUT_BOUND) == -INPUT_BOUND      # the bound itself is good
    assert h.held == {'x': 2}
    assert h.values('v', [1.0, bad]) is None and h.values('v', [1.0, 2.0]) == [1.0, 2.0]
    assert h.values('v', [bad, 0.0]) == [1.0, 2.0]


def _unstable():
    """A PD on the tip with the wrong gain (kp = +3): the loop diverges."""
    return load_scenario(SC / 'robust_carbon.yaml', [
        'controller={type: pid, a: 0.02, kp: 3.0, kv: 0.07447, ki: 0.0, '
        'compensate_coupling: true, km: thesis}', 'duration=3.0', 'noise={strain_std: 0.0}'])


def test_the_divergence_monitor_trips_an_unstable_loop_at_the_first_limit_crossed():
    from flexarm_core.safety import DivergenceMonitor
    sc = _unstable()
    res, _ = sc.run()
    lim, dt = sc.platform.limits, sc.sample_time
    th, tt = res.outputs['theta_m'][0], res.outputs['theta_t'][0]
    sat = np.abs(res.requested[0]) > sc.platform.actuator.v_max
    # the test's own reading of the run: the first sample past a bound
    over_angle = np.nonzero(np.abs(th) > lim.motor_angle)[0]
    over_defl = np.nonzero(np.abs(th - tt) > lim.deflection)[0]
    run = np.zeros(len(sat))
    for k in range(len(sat)):
        run[k] = (run[k - 1] + dt if k else dt) if sat[k] else 0.0
    over_sat = np.nonzero(run > lim.saturation_time + 1e-12)[0]
    first = min(x[0] for x in (over_angle, over_defl, over_sat) if len(x))
    assert 0 < first < len(th) - 1                 # it does diverge within the run
    mon = DivergenceMonitor(lim, dt)
    trips = [bool(mon.update(th[k], th[k] - tt[k], sat[k])) for k in range(len(th))]
    assert trips.index(True) == first
    assert all(trips[first:]) and mon.trips == 1   # latched: one trip, held
    assert 'beyond the limit' in mon.tripped and '~/reset' in mon.tripped
    mon.reset()
    assert not mon.tripped and not mon.update(0.0, 0.0, False)


def test_a_stable_manoeuvre_never_trips_the_divergence_monitor():
    from flexarm_core.safety import DivergenceMonitor
    sc = load_scenario(SC / 'robust_carbon.yaml')
    res, _ = sc.run()
    th, tt = res.outputs['theta_m'][0], res.outputs['theta_t'][0]
    mon = DivergenceMonitor(sc.platform.limits, sc.sample_time)
    sat = np.abs(res.requested[0]) > sc.platform.actuator.v_max
    assert not any(mon.update(th[k], th[k] - tt[k], sat[k]) for k in range(len(th)))
    # the margin: the manoeuvre's peak deflection (0.22 rad) is inside half the bound
    assert np.abs(th - tt).max() < 0.5 * sc.platform.limits.deflection


def test_platform_limits_are_read_from_the_file_and_refused_when_not_positive(tmp_path):
    import yaml
    from flexarm_core.errors import ConfigError
    from flexarm_core.paths import config_dir
    from flexarm_core.platforms import load_platform
    data = yaml.safe_load((config_dir() / 'platforms' / 'carbon_fibre.yaml').read_text())
    data['limits'] = {'motor_angle': 3.0, 'deflection': 0.1}
    p = tmp_path / 'mine.yaml'
    p.write_text(yaml.safe_dump(data))
    lim = load_platform(p).limits
    assert (lim.motor_angle, lim.deflection, lim.saturation_time) == (3.0, 0.1, 0.5)
    data['limits'] = {'deflection': -1.0}
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match='limits.deflection'):
        load_platform(p)
