"""Benchmark: one realtime graph run per controller, across processes (issue 15).

Each of the study's controllers (``flexarm_core.study.peers``, designed at 60.82 g, the 1 rad in
1 s move, the thesis' gauge noise) runs once on the node graph in real time at 500 Hz, every
node its own process (the plant, the two estimators, the trajectory server, the controller,
the recorder, as ``flexarm demo --realtime`` starts them): the cross-process case, where a
command reaches the plant one sample late or more.  Printed per controller: the residual
vibration 1 s after the reference (rad) beside the study's offline figure with one extra
sample of delay, the command noise, the plant's overruns, and whether it tolerates the
realtime loop (residual under 1 % of the move, or within 1.1x of the offline figure).
Realtime figures depend on the machine's load: a run, not a test.

    python3 benchmarks/bench_realtime_controllers.py [--json] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import tempfile

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--out', help='directory for the bags and records (default: temporary)')
    args = ap.parse_args()
    from flexarm_core.metrics import residual_vibration
    from flexarm_core.scenario import load_scenario
    from flexarm_core.study.peers import command_noise, NOMINAL, run_study
    from flexarm_ros.cli.demo import _part, _scenario_file, CHOICES
    from flexarm_ros.graph.domains import localhost_env, reserved_domain
    offline = run_study(payloads=(NOMINAL,), seeds=1, command_delay=1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp, reserved_domain() as domain:
        out = Path(args.out or tmp)
        out.mkdir(parents=True, exist_ok=True)
        env = localhost_env(domain)
        for kind, study_name in CHOICES.items():
            name = f'rt_{kind}'
            scenario = _scenario_file(out, name, kind, NOMINAL, None)
            _part(out, name, scenario, f'{kind}_controller', True, env)
            rec = np.load(out / f'{name}.npz')
            t_end = load_scenario(scenario).build_reference().end_time
            resid = float(residual_vibration(rec['t'], rec['theta_t'][None, :],
                                             t_end + 1.0)[0])
            ref = offline.at(study_name, 'residual_after_1s')
            rows.append({'controller': study_name, 'residual_after_1s': resid,
                         'offline_one_sample_delay': ref,
                         'command_noise': float(command_noise(rec['t'], rec['command'])[0]),
                         'overruns': int(rec['overruns']),
                         'watchdog_zeroed': int(rec['guard_watchdog']),
                         'tolerates': bool(resid < 0.01 or resid <= 1.1 * ref)})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print('| controller | residual 1 s after, realtime (rad) | offline, one sample of delay '
              '(rad) | command noise (V) | plant overruns | watchdog 0 V samples | '
              'tolerates |')
        print('|---|---|---|---|---|---|---|')
        for r in rows:
            print(f"| {r['controller']} | {r['residual_after_1s']:.3g} | "
                  f"{r['offline_one_sample_delay']:.3g} | {r['command_noise']:.3g} | "
                  f"{r['overruns']} | {r['watchdog_zeroed']} | "
                  f"{'yes' if r['tolerates'] else 'no'} |")
    return 0


if __name__ == '__main__':
    sys.exit(main())
