"""Samples a controller never read: bridged, so that its command never kicks (issue #23)."""

import numpy as np
import pytest

from flexarm_core.control.base import Measurement
from flexarm_core.control.gaps import GapBridge
from flexarm_core.scenario import load_scenario

SCENARIOS = ['robust_carbon', 'adaptive_carbon', 'wave_carbon', 'lqr_carbon', 'shaped_carbon',
             'ch3_inversion_digital', 'default']


def _controller(name):
    sc = load_scenario(f'config/scenarios/{name}.yaml')
    ctrl = sc.build_controller()
    ctrl.reset(1)
    return ctrl, sc.sample_time


def _sample(k, dt):
    """Sensors and reference linear in time: a ramp of the arm and of its reference."""
    t = k * dt
    meas = Measurement(t=t, theta_m=np.array([0.01 + 0.3 * t]),
                       g_coup=np.array([-0.002 + 0.01 * t]))
    return meas, np.array([0.02 + 0.5 * t, 0.5, 0.0, 0.0, 0.0])


@pytest.mark.parametrize('name', SCENARIOS)
@pytest.mark.parametrize('gap', [2, 7, 60])
def test_after_a_gap_the_command_is_the_one_of_the_complete_sequence(name, gap):
    # inputs linear in time: the interpolated samples are the missing ones, so every
    # command from the gap on equals the one of the controller that read every sample
    # (to the rounding of the interpolation, 1e-16 relative, through the filters' gains)
    ctrl, dt = _controller(name)
    full = [float(ctrl.command(*_sample(k, dt))[0]) for k in range(300)]
    ctrl, _ = _controller(name)
    bridge = GapBridge(dt)
    ks = list(range(0, 100)) + list(range(99 + gap, 300))
    got = {k: float(bridge.command(ctrl, *_sample(k, dt))[0]) for k in ks}
    assert bridge.bridged == gap - 1 and bridge.restarts == 0
    np.testing.assert_allclose([got[k] for k in ks], [full[k] for k in ks],
                               rtol=1e-9, atol=1e-12)


def test_without_the_bridge_the_motor_pd_kicks_by_the_gap_times_its_velocity_gain():
    # the motor PD's velocity is (theta_m[k] - theta_m[k-1]) / dt: read across a gap of n
    # samples it is n times the true 0.3 rad/s, and V = nr (Kpm e - Kvm theta_m') moves by
    # nr Kvm (n - 1) 0.3 (22.8 V for a 60-sample gap: the kick the bridge prevents)
    ctrl, dt = _controller('default')
    nr, kvm = ctrl.inner.config.nr, ctrl.inner.config.kvm
    full = [float(ctrl.command(*_sample(k, dt))[0]) for k in range(200)]
    ctrl, _ = _controller('default')
    for k in range(100):
        ctrl.command(*_sample(k, dt))
    n = 60
    direct = float(ctrl.command(*_sample(99 + n, dt))[0])
    assert abs(direct - full[99 + n]) == pytest.approx(nr * kvm * (n - 1) * 0.3, rel=1e-6)


def test_a_gap_over_the_bound_restarts_the_state_as_a_fresh_controller_would():
    ctrl, dt = _controller('adaptive_carbon')
    bridge = GapBridge(dt, max_gap=100)
    for k in range(50):
        bridge.command(ctrl, *_sample(k, dt))
    got = float(bridge.command(ctrl, *_sample(49 + 101, dt))[0])
    fresh, _ = _controller('adaptive_carbon')
    assert got == pytest.approx(float(fresh.command(*_sample(150, dt))[0]), abs=1e-12)
    assert bridge.restarts == 1 and bridge.bridged == 0


def test_a_bridge_refuses_a_bad_sample_time_or_bound_naming_it():
    with pytest.raises(ValueError, match='sample_time'):
        GapBridge(0.0)
    with pytest.raises(ValueError, match='max_gap'):
        GapBridge(0.002, max_gap=-1)
