"""Benchmark: 10 s at 2 ms of the closed loop on the single-mass plant.

Side by side in one run: flexarm's simulator (one run, and a batch of 2000 runs with
independent strain noise) against ``scipy.signal.dlsim`` on the same discretised closed loop
(the motor PD and the plant as one LTI system, one run; dlsim cannot close a loop around a
controller object, so it gets the easier problem).  Reports steps/s (run-steps per second)
and the ratios.  Target: the 2000-run batch in under 5 s on a 2-core machine.

    python benchmarks/bench_simulation.py [--batch 2000] [--json]
"""

import argparse
import json
import time

import numpy as np
from scipy import signal

from flexarm_core.control.motor import gains_from_a, MotorPD, MotorPDConfig, MotorPDController
from flexarm_core.models import single_mass_model
from flexarm_core.platforms import load_platform
from flexarm_core.sensors import Encoder, StrainCalibration, StrainGauge
from flexarm_core.simulation import analog_servo, SensorSetup, simulate
from flexarm_core.trajectory.reference import Ramp


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--batch', type=int, default=2000)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    p = load_platform('carbon_fibre')
    act = p.actuator
    dt, dur = 0.002, 10.0
    n = int(round(dur / dt)) + 1
    g = gains_from_a(act.jm, act.nu, act.km, 0.02)
    cfg = MotorPDConfig(g.kpm, g.kvm, act.nr, act.km, dt, compensate_coupling=True)
    plant = single_mass_model(p)
    ref = Ramp(1.0, 1.0, t0=0.1)
    gauge = StrainGauge.for_platform(p, 1e-3)
    sens = SensorSetup(Encoder(act.nr and p.sensors.encoder_resolution), gauge,
                       StrainCalibration(gauge.gain), 0)

    def run(batch: int) -> float:
        ctrl = MotorPDController(MotorPD(cfg))
        t0 = time.perf_counter()
        simulate(plant, ctrl, ref, dur, dt, sens, act.v_max, batch=batch)
        return time.perf_counter() - t0

    run(1)   # warm-up
    t_one = min(run(1) for _ in range(3))
    t_batch = run(args.batch)
    # dlsim on the analog-servo closed loop (same plant, reference as input)
    closed = analog_servo(plant, cfg)
    ad, bd = closed.discretize(dt)
    sys_d = (ad, bd[:, :1], closed.c[:2], closed.d[:2, :1], dt)
    u = ref.derivatives(np.arange(n) * dt)[:, 0]
    t0 = time.perf_counter()
    for _ in range(3):
        signal.dlsim(sys_d, u)
    t_dlsim = (time.perf_counter() - t0) / 3
    rows = {
        'steps': n,
        'single_run_s': t_one, 'single_run_steps_per_s': n / t_one,
        'batch': args.batch, 'batch_s': t_batch,
        'batch_run_steps_per_s': n * args.batch / t_batch,
        'dlsim_single_s': t_dlsim, 'dlsim_steps_per_s': n / t_dlsim,
        'ratio_batch_vs_dlsim_per_run_step': (n * args.batch / t_batch) / (n / t_dlsim),
        'ratio_single_vs_dlsim': t_one / t_dlsim,
        'target_batch_under_5_s': t_batch < 5.0,
    }
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for k, v in rows.items():
            print(f'{k:40s} {v:.4g}' if isinstance(v, float) else f'{k:40s} {v}')


if __name__ == '__main__':
    main()
