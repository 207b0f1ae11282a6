"""Benchmark: the Table 5.7 study as one batch.

5 payloads x 2000 noise seeds x 10 s at 2 ms (10000 closed-loop runs of the adaptive PD with
the online payload estimator, strain noise variance 1e-5, wf = 10 rad/s) on the single-mass
carbon-fibre arm.  Reports the wall time (target < 30 s on the 2-core machine), the
acceptance rate, time and error per payload.

    python benchmarks/bench_table_5_7.py [--seeds 2000] [--duration 10] [--json]
"""

import argparse
import json
import time

import numpy as np

from flexarm_core.scenario import scenario_from_dict
from flexarm_core.simulation import simulate

PAYLOADS = [0.02134, 0.06082, 0.09982, 0.15023, 0.19992]


def main() -> None:
    """Run the study and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--seeds', type=int, default=2000)
    ap.add_argument('--duration', type=float, default=10.0)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=0.06082, payloads=PAYLOADS,
        batch=args.seeds, model={'type': 'single_mass'}, sample_time=0.002,
        duration=args.duration, v_max=20.0, reference=dict(type='step', target=1.0),
        controller=dict(type='adaptive', a=0.02, compensate_coupling=True,
                        estimator=dict(model='single_mass', wf=10.0)),
        noise={'strain_variance': 1e-5, 'seed': 5}))
    t0 = time.perf_counter()
    plants = sc.build_plants()
    ctrl = sc.build_controller(plants[0])
    act = sc.platform.actuator
    res = simulate(plants, ctrl, sc.build_reference(), sc.duration, sc.sample_time,
                   sc.sensors(), act.v_max, batch=sc.runs, record=('theta_t',))
    wall = time.perf_counter() - t0
    st = ctrl._last_state
    pl = np.array(sc.run_payloads())
    rows = []
    for m in PAYLOADS:
        sel = pl == m
        acc = st.accepted[sel]
        est = st.payload[sel][acc]
        rows.append({'payload': m, 'accepted': float(acc.mean()),
                     'mean_time_s': float(np.mean(st.time_accepted[sel][acc])),
                     'mean_estimate': float(est.mean()),
                     'mean_error_pct': float((est.mean() / m - 1) * 100),
                     'max_abs_error_pct': float(np.max(np.abs(est / m - 1)) * 100)})
    import resource
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024   # Linux: KiB
    out = {'runs': sc.runs, 'steps': len(res.t), 'wall_s': wall,
           'run_steps_per_s': sc.runs * len(res.t) / wall, 'target_under_30_s': wall < 30,
           'peak_rss_mb': peak_mb, 'rows': rows}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{out['runs']} runs x {out['steps']} steps in {wall:.1f} s "
              f"({out['run_steps_per_s']:.3g} run-steps/s), peak RSS {peak_mb:.0f} MB")
        for r in rows:
            print('  {payload:.5f} kg: accepted {accepted:.3f}, t {mean_time_s:.3f} s, '
                  'mean {mean_estimate:.5f} kg ({mean_error_pct:+.2f} %), '
                  'max |err| {max_abs_error_pct:.1f} %'.format(**r))


if __name__ == '__main__':
    main()
