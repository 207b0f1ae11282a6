"""Benchmark: the comparison study in-process and on a local dask cluster of two workers.

Runs ``flexarm_core.study.peers.run_study`` (eleven controllers, eight payloads, three seeds: one
batched simulation per controller) in this process, then starts a ``dask scheduler`` and a
``dask worker`` with two worker processes (one thread each) on localhost and runs the same
study there, side by side in one run; checks the two give the same numbers and prints the
wall times and their ratio (median of ``--repeat`` runs each; the cluster's start-up is not
counted).

    python benchmarks/bench_compare.py [--repeat 3] [--json]
"""

import argparse
import json
import sys
import time

import numpy as np

from flexarm_core.study.peers import run_study
from flexarm_core.study.sweep import local_cluster


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    with local_cluster(workers=2) as addr:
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
