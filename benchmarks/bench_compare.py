"""Benchmark: the comparison study in-process and on a local dask cluster of two workers.

Runs ``flexarm_core.study.run_study`` (nine controllers, eight payloads, three seeds: one
batched simulation per controller) in this process, then starts a ``dask scheduler`` and a
``dask worker`` with two worker processes (one thread each) on localhost and runs the same
study there, side by side in one run; checks the two give the same numbers and prints the
wall times and their ratio (median of ``--repeat`` runs each; the cluster's start-up is not
counted).

    python benchmarks/bench_compare.py [--repeat 3] [--json]
"""

import argparse
import json
import socket
import subprocess
import sys
import time

import numpy as np

from flexarm_core.study import run_study


def _cluster():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    addr = f'tcp://127.0.0.1:{port}'
    procs = [subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_scheduler',
                               '--host', '127.0.0.1', '--port', str(port), '--no-dashboard'],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    procs.append(subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_worker', addr,
                                   '--nworkers', '2', '--nthreads', '1', '--no-dashboard'],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from distributed import Client
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            with Client(addr, timeout=10) as c:
                if len(c.scheduler_info()['workers']) >= 2:
                    return addr, procs
        except OSError:
            pass
        time.sleep(0.5)
    raise SystemExit('the dask workers did not come up')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    addr, procs = _cluster()
    try:
        local, remote = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            a = run_study()
            local.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            b = run_study(scheduler=addr)
            remote.append(time.perf_counter() - t0)
        same = all(np.array_equal(a.metrics[n][k], b.metrics[n][k], equal_nan=True)
                   for n in a.metrics for k in a.metrics[n])
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(30)
    out = {'in_process_s': float(np.median(local)), 'dask_two_workers_s': float(np.median(remote)),
           'ratio_dask_over_in_process': float(np.median(remote) / np.median(local)),
           'identical': bool(same), 'repeat': args.repeat}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        here, there = out['in_process_s'], out['dask_two_workers_s']
        print(f'study in-process {here:.2f} s, on two dask workers {there:.2f} s '
              f'(x{there / here:.2f}), identical: {same}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
