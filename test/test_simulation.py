"""Simulator: batching, safety layer, sensors, metrics."""

import numpy as np
import pytest

from flexarm_core.control.base import Controller
from flexarm_core.control.motor import gains_from_a, MotorPD, MotorPDConfig, MotorPDController
from flexarm_core.metrics import overshoot, residual_vibration, settling_time
from flexarm_core.models import single_mass_model
from flexarm_core.sensors import Encoder, StrainCalibration, StrainGauge
from flexarm_core.simulation import SensorSetup, simulate
from flexarm_core.trajectory.reference import Ramp, Step


def _sensors(p, std=0.0, seed=0):
    g = StrainGauge.for_platform(p, std)
    return SensorSetup(Encoder(0.0), g, StrainCalibration(g.gain), seed)


def _pd(p, a=0.02):
    act = p.actuator
    g = gains_from_a(act.jm, act.nu, act.km, a)
    return MotorPDController(MotorPD(MotorPDConfig(g.kpm, g.kvm, act.nr, act.km, 0.002)))


def test_a_payload_batch_equals_the_runs_done_one_by_one(carbon):
    payloads = [0.02134, 0.06082, 0.19992]
    plants = [single_mass_model(carbon, m) for m in payloads]
    ref = Ramp(1.0, 1.0, t0=0.1)
    batch = simulate(plants, _pd(carbon), ref, 2.0, 0.002, _sensors(carbon), 2.0)
    for i, pl in enumerate(plants):
        one = simulate(pl, _pd(carbon), ref, 2.0, 0.002, _sensors(carbon), 2.0)
        np.testing.assert_allclose(batch.theta_t[i], one.theta_t[0], rtol=0, atol=1e-12)


def test_noise_seed_batch_is_reproducible_and_runs_differ(carbon):
    pl = single_mass_model(carbon)
    ref = Step(0.5, t0=0.1)
    r1 = simulate(pl, _pd(carbon), ref, 1.0, 0.002, _sensors(carbon, 0.01, 7), 2.0, batch=20)
    r2 = simulate(pl, _pd(carbon), ref, 1.0, 0.002, _sensors(carbon, 0.01, 7), 2.0, batch=20)
    np.testing.assert_array_equal(r1.measured_g_coup, r2.measured_g_coup)
    noise = r1.measured_g_coup - r1.outputs['g_coup']
    # 10020 samples: the sample std is within 3 % (about 4 standard errors)
    assert noise.std() == pytest.approx(0.01, rel=0.03)
    assert not np.allclose(noise[0], noise[1])


class _Wild(Controller):
    """Asks for 100 V, then NaN."""

    name = 'wild'

    def motor_reference(self, meas, ref):
        return meas.theta_m

    def command(self, meas, ref):
        return np.full_like(meas.theta_m, np.nan if meas.t > 0.1 else 100.0)


def test_commands_are_saturated_and_a_nan_never_reaches_the_motor(carbon):
    pl = single_mass_model(carbon)
    res = simulate(pl, _Wild(_pd(carbon).inner), Step(0.0), 0.3, 0.002, _sensors(carbon),
                   carbon.actuator.v_max)
    assert np.all(np.isfinite(res.command))
    assert np.max(np.abs(res.command)) == carbon.actuator.v_max
    assert np.all(res.command[0, res.t > 0.1] == 0.0)
    assert np.isnan(res.requested[0, -1])


def test_encoder_quantises_to_its_resolution():
    enc = Encoder(7e-5)
    q = enc.measure(np.array([0.0, 3.4e-5, 3.6e-5, 1.0]))
    np.testing.assert_allclose(q, [0.0, 0.0, 7e-5, round(1.0 / 7e-5) * 7e-5])


def test_half_bridge_gain_follows_the_bending_strain(carbon):
    g = StrainGauge.for_platform(carbon)
    s, link = carbon.sensors, carbon.link
    # 1 N m at the root: eps = M (d/2) / (E I); half bridge: V = Vexc GF eps / 2
    eps = 1.0 * link.diameter / 2 / link.ei
    assert g.raw(1.0) == pytest.approx(s.amplifier_gain * s.bridge_excitation
                                       * s.gauge_factor * eps / 2, rel=1e-12)
    cal = StrainCalibration(g.gain).tared(StrainGauge(g.gain, offset=0.3).raw(np.zeros(5)))
    assert cal.torque(StrainGauge(g.gain, offset=0.3).raw(0.25)) == pytest.approx(0.25)


def test_metrics_of_a_known_second_order_response():
    # underdamped unit step: overshoot exp(-pi zeta / sqrt(1 - zeta^2))
    zeta, wn = 0.3, 10.0
    t = np.arange(0, 10, 1e-4)
    wd = wn * np.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta ** 2)
                                      * np.sin(wd * t))
    assert overshoot(y, 1.0, 0.0) == pytest.approx(np.exp(-np.pi * zeta / np.sqrt(1 - zeta ** 2)),
                                                   rel=1e-4)
    # 2 % settling ~ 4 / (zeta wn) for the envelope; the exact crossing is below it
    ts = settling_time(t, y, 1.0, 0.0)
    assert 0.8 * 4 / (zeta * wn) < ts < 4.2 / (zeta * wn)
    tp = np.linspace(0, 10 * 2 * np.pi / 7, 20001)    # ten whole periods
    amp = residual_vibration(tp, 1 + 0.01 * np.sin(7 * tp), 0.0)
    assert amp == pytest.approx(0.01, rel=1e-3)
