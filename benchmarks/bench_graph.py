"""Benchmark: the node graph in lockstep (separate processes and one process) and realtime.

Runs the robust-controller graph of launch/sim.launch.yaml (plant_sim,
strain_torque_estimator, payload_estimator, trajectory_server, robust_controller) on a
private ROS domain and reports lockstep steps/s (the plant's wall time from sample 1 to
the last of the 1501 samples) as separate processes, in one process over DDS
(``--single-process --no-intra-process``) and in one process with intra-process delivery
(``--single-process``), and for realtime runs at 500 Hz (separate processes with and
without SCHED_FIFO, quiet and with a busy loop on each core; one process) the
sample-to-command latency p50/p99 over all samples, the fraction of samples driven by a
command answering another sample (``not_fresh``: held by the age rule, or 0 V) and the
fraction at 0 V by the age rule (``zero_volt``: stale, missing), from the plant's record,
and the share of CPU time the hypervisor took from the VM meanwhile (``cpu_steal``).
Measured in the same run, for ratios: ROS-NOTES' 3-process 3-hop rclpy loop
(benchmarks/hop_loop.py) and a bare Python loop sleeping to 500 Hz ticks, quiet and
loaded (the machine's own late ticks, a floor for the missed fraction).

    python benchmarks/bench_graph.py [--json]
    python benchmarks/bench_graph.py --variance N [--json]

``--variance N``: only the quiet realtime run across processes at SCHED_FIFO 40, N times
with the nodes' startup heap frozen (``gc.freeze``, the default) and N times without
(``FLEXARM_GC_FREEZE=0``), alternating, each with the bare loop's late ticks and the CPU
steal of its own minute: the spread of the no-fresh-command fraction run to run, and
whether the cyclic garbage collector's full passes are its cause.
"""

import argparse
import json
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from flexarm_ros.graph.domains import localhost_env, reserved_domain
from flexarm_ros.graph.launch_file import launch_text
from flexarm_ros.graph.processes import busy_loops

DOMAIN = 0     # set in main() from flexarm_ros.graph.domains

ROOT = Path(__file__).resolve().parent.parent
SC = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')


def _launch(tmp: Path, mode: str, duration: float, launch: str, priority: int = 0,
            gc_freeze: bool = True) -> dict:
    """Run the graph; ``launch`` is processes | single-dds | single (intra-process)."""
    out = tmp / f'{mode}_{launch}_{priority}.npz'
    nodes = [{'exec': n, 'params': {'scenario': SC, 'play_scenario': True,
                                    'realtime_priority': priority}} for n in
             ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
              'robust_controller')]
    nodes.append({'exec': 'plant_sim', 'shutdown': True,
                  'params': {'scenario': SC, 'wait_for_subscribers': 2, 'mode': mode,
                             'realtime_priority': priority,
                             'duration': duration, 'record_path': str(out),
                             'watchdog_timeout': 0.5 if mode == 'lockstep' else 0.02}})
    desc = tmp / 'graph.launch.yaml'
    desc.write_text(launch_text(nodes))
    env = localhost_env(DOMAIN)
    if not gc_freeze:
        env['FLEXARM_GC_FREEZE'] = '0'
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'launch', str(desc)]
    if launch != 'processes':
        cmd.append('--single-process')
    if launch == 'single-dds':
        cmd.append('--no-intra-process')
    subprocess.run(cmd, env=env, check=True, capture_output=True, timeout=600)
    return dict(np.load(out))


def lockstep_rate(rec: dict) -> float:
    """Lockstep samples per second of wall time.

    Samples per second of wall time, publish of sample 1 to publish of the last (sample
    0 carries the start handshake).
    """
    wall = rec['wall']
    return (len(wall) - 2) / (wall[-1] - wall[1])


def realtime_figures(rec: dict, period: float) -> dict:
    """Sample-to-command latency and freshness of a realtime run.

    The latency of a sample is the first command arrival after its publication (the
    percentiles over every sample, one without an arrival before the next tick counted as
    infinite).  Freshness from the plant's record of the age rule: ``age`` is the age of
    the command that drove each sample (0: it answered that sample; -1: 0 V).
    """
    wall = rec['wall']
    arr = np.sort(rec['command_wall'])
    ends = np.append(wall[1:], wall[-1] + period)
    idx = np.searchsorted(arr, wall)
    first = np.append(arr, np.inf)[idx]
    answered = first < ends
    lat = np.where(answered, first - wall, np.inf)
    age = rec['age']
    return {'latency_p50_ms': float(np.percentile(lat, 50, method='higher') * 1e3),
            'latency_p99_ms': float(np.percentile(lat, 99, method='higher') * 1e3),
            'not_fresh_fraction': float(np.mean(age != 0)),
            'zero_volt_fraction': float(np.mean(age < 0)),
            'oldest_applied': int(age.max()),
            'overrun_fraction': float(rec['overruns']) / len(wall)}


def cpu_times() -> list[int]:
    """The machine's CPU time counters (``/proc/stat``'s ``cpu`` line, clock ticks)."""
    with open('/proc/stat') as f:
        return [int(x) for x in f.readline().split()[1:]]


def steal_fraction(before: list[int], after: list[int]) -> float:
    """Share of the CPU time between two :func:`cpu_times` the hypervisor took (steal).

    A virtual CPU the host does not run stops every process of the guest, FIFO or not: a
    run with steal above the bare loop's share tells a noisy host, not a slow graph.
    """
    d = [a - b for a, b in zip(after, before)]
    return d[7] / sum(d[:8]) if sum(d[:8]) else 0.0


def tick_baseline(period: float, seconds: float) -> float:
    """The machine's own share of late ticks.

    The machine's own share of late ticks: a bare loop sleeping to each tick of
    ``period`` and skipping lost ticks, as the realtime plant does; the fraction of ticks
    woken more than a period late (each would miss its sample whatever the graph did).
    """
    late, nxt = 0, time.monotonic()
    n = int(seconds / period)
    for _ in range(n):
        nxt += period
        while True:
            left = nxt - time.monotonic()
            if left <= 0:
                break
            time.sleep(left)
        lag = time.monotonic() - nxt
        if lag > period:
            late += 1
            nxt += period * int(lag / period)
    return late / n


def hop_loop(n: int) -> float:
    """ROS-NOTES' 3-process, 3-hop rclpy loop (benchmarks/hop_loop.py): steps/s."""
    env = localhost_env(DOMAIN)
    script = str(Path(__file__).with_name('hop_loop.py'))
    others = [subprocess.Popen([sys.executable, script, r, str(n)], env=env)
              for r in ('b', 'c')]
    try:
        out = subprocess.run([sys.executable, script, 'a', str(n)], env=env, check=True,
                             capture_output=True, text=True, timeout=300)
    finally:
        for p in others:
            p.send_signal(signal.SIGINT)
            p.wait(20)
    return float(out.stdout.split()[-1])


def variance(tmp: Path, n: int) -> list[dict]:
    """``n`` quiet FIFO-40 realtime runs with the heap frozen and ``n`` without, alternating."""
    runs = []
    for i in range(2 * n):
        freeze = i % 2 == 0
        late = tick_baseline(0.002, 5.0)
        before = cpu_times()
        rec = _launch(tmp, 'realtime', 20.0, 'processes', 40, gc_freeze=freeze)
        figures = realtime_figures(rec, 0.002)
        runs.append({'run': i // 2, 'gc_freeze': freeze, **figures,
                     'cpu_steal_fraction': steal_fraction(before, cpu_times()),
                     'bare_loop_late_tick_fraction': late})
    return runs


def main() -> None:
    """Run the configurations and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--variance', type=int, default=0, metavar='N',
                    help='only the quiet FIFO-40 run, N times with and N without gc.freeze')
    args = ap.parse_args()
    if args.variance < 0:
        ap.error('--variance: must be >= 0')
    out = {}
    global DOMAIN
    if args.variance:
        with reserved_domain() as DOMAIN, tempfile.TemporaryDirectory() as d:
            runs = variance(Path(d), args.variance)
        if args.json:
            print(json.dumps(runs, indent=2))
            return
        for r in runs:
            print('  '.join(f'{k} {v:.4g}' if isinstance(v, float) else f'{k} {v}'
                            for k, v in r.items()))
        for freeze in (True, False):
            nf = [r['not_fresh_fraction'] for r in runs if r['gc_freeze'] == freeze]
            zv = [r['zero_volt_fraction'] for r in runs if r['gc_freeze'] == freeze]
            print(f'gc_freeze {freeze}: 0 V {min(zv):.2%} .. {max(zv):.2%}, '
                  f'not fresh {min(nf):.2%} .. {max(nf):.2%} over {len(nf)} runs')
        return
    with reserved_domain() as DOMAIN, tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        out['reference_3hop_loop_processes_steps_per_s'] = hop_loop(1500)
        for launch in ('processes', 'single-dds', 'single'):
            rec = _launch(tmp, 'lockstep', 3.0, launch)
            out[f'lockstep_{launch}_steps_per_s'] = lockstep_rate(rec)
        out['lockstep_processes_over_3hop_loop'] = (
            out['lockstep_processes_steps_per_s'] /
            out['reference_3hop_loop_processes_steps_per_s'])
        for load in ('quiet', 'busy'):
            with busy_loops(2 if load == 'busy' else 0):
                out[f'baseline_500hz_bare_loop_late_tick_fraction_{load}'] = \
                    tick_baseline(0.002, 10.0)
                for launch, prio in (('processes', 0), ('processes', 40), ('single', 0)):
                    if launch == 'single' and load == 'busy':
                        continue
                    before = cpu_times()
                    rec = _launch(tmp, 'realtime', 20.0, launch, prio)
                    figures = realtime_figures(rec, 0.002)
                    figures['cpu_steal_fraction'] = steal_fraction(before, cpu_times())
                    for k, v in figures.items():
                        out[f'realtime_500hz_{launch}_fifo{prio}_{load}_{k}'] = v
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f'{k:50s} {v:.4g}')


if __name__ == '__main__':
    main()
