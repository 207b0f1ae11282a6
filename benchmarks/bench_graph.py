"""Benchmark: the node graph in lockstep (separate processes and one process) and realtime.

Runs the robust-controller graph of config/launch/robust_lockstep.yaml (plant_sim,
strain_torque_estimator, payload_estimator, trajectory_server, robust_controller) on a
private ROS domain and reports lockstep steps/s (from the plant's own timing of the 1501
samples, start-up excluded) for both launch modes, and for a realtime run at 500 Hz the
sample-to-command latency p50/p99 and the fraction of samples without a fresh command.

    python benchmarks/bench_graph.py [--json]
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
SC = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')


def _launch(tmp: Path, single: bool, mode: str, duration: float) -> dict:
    out = tmp / f'{mode}_{single}.npz'
    nodes = [{'node': n, 'parameters': {'scenario': SC}} for n in
             ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
              'robust_controller')]
    nodes.append({'node': 'plant_sim', 'main': True,
                  'parameters': {'scenario': SC, 'wait_for_subscribers': 3, 'mode': mode,
                                 'duration': duration, 'record_path': str(out),
                                 'watchdog_timeout': 0.5 if mode == 'lockstep' else 0.02}})
    desc = tmp / 'graph.yaml'
    desc.write_text(yaml.safe_dump({'namespace': '/flexarm', 'nodes': nodes}))
    env = dict(os.environ, ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'launch', str(desc)]
    if single:
        cmd.append('--single-process')
    subprocess.run(cmd, env=env, check=True, capture_output=True, timeout=600)
    rec = np.load(out)
    lat = rec['latency']
    steps = len(rec['t'])
    busy = float(np.nansum(lat))
    return {'steps': steps, 'latency': lat, 'rec': rec, 'busy_s': busy}


def main() -> None:
    """Run the three configurations and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    out = {}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for single in (False, True):
            r = _launch(tmp, single, 'lockstep', 3.0)
            # each lockstep step = publish + wait for the answer; latency covers the loop
            key = 'single_process' if single else 'separate_processes'
            out[f'lockstep_{key}_steps_per_s'] = r['steps'] / r['busy_s']
        r = _launch(tmp, False, 'realtime', 10.0)
        lat = r['latency']
        fresh = np.isfinite(lat)
        out['realtime_500hz_latency_p50_ms'] = float(np.nanpercentile(lat, 50) * 1e3)
        out['realtime_500hz_latency_p99_ms'] = float(np.nanpercentile(lat, 99) * 1e3)
        out['realtime_500hz_missed_fraction'] = float(1 - fresh.mean())
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f'{k:45s} {v:.4g}')


if __name__ == '__main__':
    main()
