"""The metrics (flexarm_core.metrics) on analytic signals, against their closed forms."""

import math

import numpy as np
import pytest

from flexarm_core.metrics import (motor_energy, overshoot, peak_voltage, residual_vibration,
                                  settling_time, steady_state_error, to_jsonable)

DT = 1e-4


def _second_order_step(zeta, w, t):
    """Unit step response of w^2 / (s^2 + 2 zeta w s + w^2)."""
    wd = w * math.sqrt(1 - zeta ** 2)
    return 1 - np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) *
                                        np.sin(wd * t))


@pytest.mark.parametrize('zeta', [0.1, 0.3, 0.6])
def test_overshoot_of_a_second_order_step_is_its_closed_form(zeta):
    w = 20.0
    t = np.arange(0, 3.0, DT)
    y = _second_order_step(zeta, w, t)
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    # sampled at DT the peak is missed by at most (wd DT)^2 / 8 of the oscillation amplitude
    assert overshoot(y, 1.0, 0.0) == pytest.approx(expected, abs=(w * DT) ** 2)
    # the same move downwards, from 2 rad to 1 rad
    assert overshoot(2.0 - y, 1.0, 2.0) == pytest.approx(expected, abs=(w * DT) ** 2)


@pytest.mark.parametrize('zeta', [0.1, 0.3, 0.6])
def test_settling_time_lies_within_half_a_period_before_the_envelope_bound(zeta):
    w = 20.0
    t = np.arange(0, 5.0, DT)
    ts = settling_time(t, _second_order_step(zeta, w, t), 1.0, 0.0)
    # the envelope exp(-zeta w t) / sqrt(1 - zeta^2) reaches 2 % at t_env; the response is
    # inside the band from some time in the last half period of damped oscillation before
    t_env = -math.log(0.02 * math.sqrt(1 - zeta ** 2)) / (zeta * w)
    half_period = math.pi / (w * math.sqrt(1 - zeta ** 2))
    assert t_env - half_period - DT <= ts <= t_env + DT


def test_a_run_that_never_settles_has_no_settling_time():
    t = np.arange(0, 1.0, DT)
    y = 1.05 + 0.01 * np.sin(2 * math.pi * 5 * t)       # 4-6 % off the target for ever
    assert math.isinf(settling_time(t, y, 1.0, 0.0))
    assert to_jsonable({'settling_time': settling_time(t, y, 1.0, 0.0)}) == \
        {'settling_time': None}


def test_steady_state_error_is_the_tail_offset_and_peak_voltage_the_amplitude():
    t = np.arange(0, 2.0, DT)
    y = np.where(t < 1.0, t, 0.97)
    assert steady_state_error(y, 1.0) == pytest.approx(0.03, abs=1e-15)
    v = 1.7 * np.sin(2 * math.pi * 3 * t + 0.3)
    assert peak_voltage(v) == pytest.approx(1.7, rel=(2 * math.pi * 3 * DT) ** 2)
    assert peak_voltage(-v) == peak_voltage(v)


def test_residual_vibration_is_half_the_peak_to_peak_after_the_reference_ends():
    t = np.arange(0, 2.0, DT)
    a, f = 0.02, 4.0
    y = np.where(t < 1.0, 5.0, 1.0 + a * np.sin(2 * math.pi * f * (t - 1.0)))
    assert residual_vibration(t, y, 1.0) == pytest.approx(a, rel=(2 * math.pi * f * DT) ** 2)


def test_motor_energy_is_the_integral_of_the_absolute_mechanical_power():
    # V = sin(w t), theta_m' = sin(w t): |K V theta_m'| integrates to K T / 2 over whole
    # periods; the rectangle rule is exact to O(DT) relative
    k, w = 0.21 * 50, 2 * math.pi * 2.0
    t = np.arange(0, 3.0, DT)
    e = motor_energy(t, np.sin(w * t), np.sin(w * t), k)
    assert e == pytest.approx(k * 3.0 / 2, rel=2 * DT)
    # negative work counts too (|.|): a command against the motion costs the same energy
    assert motor_energy(t, -np.sin(w * t), np.sin(w * t), k) == pytest.approx(e, rel=1e-12)
