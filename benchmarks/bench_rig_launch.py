"""Benchmark: the rig launch on the emulated rig, across processes, at rest and to a goal.

Each run: ``flexarm rig-emulator`` (adaptive_carbon, recording the rig's ground truth and
each sample's command lag), ``flexarm launch flexarm_ros rig.launch.yaml`` (every node its
own process, SCHED_FIFO 40 where permitted), 15 s from the launch at rest, ``flexarm goal
0.5``, 6 s; then
the rig's record: the largest motor excursion at rest, the tip's distance from 0.5 rad at
the end, whether the rig was ever tripped (0 V held to the end after a divergence), and the
command lag.  ``--busy`` adds a busy loop on each core.

    python benchmarks/bench_rig_launch.py [--runs 3] [--busy] [--json]
"""

import argparse
import json
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from flexarm_ros.graph.domains import localhost_env, reserved_domain
from flexarm_ros.graph.processes import busy_loops

ROOT = Path(__file__).resolve().parent.parent
SC = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')


def one_run(tmp: Path, domain: int, k: int) -> dict:
    """One run; the figures of the rig's record."""
    env = localhost_env(domain)
    port_file, rec = tmp / f'port{k}', tmp / f'rig{k}.npz'
    cli = [sys.executable, '-m', 'flexarm_ros.cli']
    emu = subprocess.Popen(cli + ['rig-emulator', SC, '--port-file', str(port_file),
                                  '--record', str(rec)], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    launch = None
    try:
        end = time.monotonic() + 60
        while not port_file.exists() and time.monotonic() < end:
            time.sleep(0.05)
        launch = subprocess.Popen(cli + ['launch', 'flexarm_ros', 'rig.launch.yaml',
                                         f'port:={port_file.read_text().strip()}',
                                         f'scenario:={SC}'], env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(15.0)                        # the nodes start; the arm at rest meanwhile
        goal = subprocess.run(cli + ['goal', '0.5', '--timeout', '60'], env=env,
                              capture_output=True, text=True, timeout=120)
        time.sleep(6.0)
    finally:
        for p in (launch, emu):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(30)
                except subprocess.TimeoutExpired:
                    p.kill()
    r = np.load(rec)
    t, th_m, th_t, cmd, lag = r['t'], r['theta_m'], r['theta_t'], r['command'], r['lag']
    dt = t[1] - t[0]
    # at rest: from 2 s of rig time to the sample the goal's move starts at (its answer
    # names it in ROS time, the rig's clock); the first version ended the window where the
    # motor passed 0.01 rad, i.e. inside the move, and read ~9 mrad of it as drift at rest
    found = re.search(r'starting at ([0-9.]+) s', goal.stdout)
    k_move = int(round(float(found.group(1)) / dt)) if found else len(t)
    rest = slice(int(2.0 / dt), max(int(2.0 / dt) + 1, k_move))
    last = slice(len(t) - int(0.5 / dt), len(t))
    tripped = bool(np.all(cmd[last] == 0.0) and abs(th_t[-1] - 0.5) > 0.02)
    return {'answer': goal.stdout.strip() or goal.stderr.strip(),
            'rest_s': float((k_move - int(2.0 / dt)) * dt),
            'rest_max_motor_excursion_rad': float(np.max(np.abs(th_m[rest] - th_m[rest][0]))),
            'final_tip_error_rad': float(abs(np.mean(th_t[last]) - 0.5)),
            'tripped': tripped,
            'lag_over_3_samples_fraction': float(np.mean(lag > 3)),
            'rig_0v_by_age_fraction': float(r['stale']) / len(t) if 'stale' in r.files else -1.0,
            'lag_max_samples': float(np.max(lag))}


def main() -> None:
    """Run and print."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--busy', action='store_true')
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    out = []
    with busy_loops(2 if args.busy else 0), reserved_domain() as domain, \
            tempfile.TemporaryDirectory() as d:
        for k in range(args.runs):
            out.append(one_run(Path(d), domain, k))
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, r in enumerate(out):
            print(k, r)


if __name__ == '__main__':
    main()
