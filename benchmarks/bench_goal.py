"""Benchmark: a goal to the trajectory server on a running realtime graph.

Starts plant_sim (realtime, 500 Hz), the estimators, adaptive_controller and
trajectory_server (holding, no scenario replay) as separate processes on a private ROS
domain, then sends goals one after another (1 rad <-> 0 rad, the next when the previous
move has ended) with the design rules ``max-accel`` and ``min-energy`` and with explicit
``alpha``/``delta`` (nothing to design).  For each it reports the time from publishing the
goal to the ``reference/status`` answer, the design time of the same move measured in this
process (``design_move``, side by side: the answer waits for the design, the samples do not)
and the largest gap in the ``reference`` stream while the goal was designed (samples).

    python benchmarks/bench_goal.py [--goals N] [--json]
"""

import argparse
import json
from pathlib import Path
import subprocess
import sys
import time

import numpy as np

from flexarm_ros.graph.domains import localhost_env, reserved_domain
from flexarm_ros.graph.processes import start_node, stop_all

ROOT = Path(__file__).resolve().parent.parent
SC = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')


def _node(env: dict, name: str, *params: str) -> subprocess.Popen:
    return start_node(env, name, [f'scenario:={SC}', *params])


def main() -> int:
    """Run the benchmark; print a table (or JSON)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--goals', type=int, default=4, help='goals per case')
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    import os
    from flexarm_core.scenario import load_scenario
    from flexarm_core.trajectory import design_move
    with reserved_domain() as domain:
        env = localhost_env(domain)
        for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
            os.environ[key] = env[key]
        import rclpy
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64, String
        procs = [_node(env, n) for n in ('strain_torque_estimator', 'payload_estimator',
                                         'adaptive_controller', 'trajectory_server')]
        procs.append(_node(env, 'plant_sim', 'mode:=realtime', 'duration:=0.0',
                           'wait_for_subscribers:=2'))
        rclpy.init()
        node = rclpy.create_node('bench_goal', namespace='/flexarm')
        refs: list[tuple[float, int]] = []          # (wall time, sample index)
        status: list[tuple[float, str]] = []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(JointState, 'reference', lambda m: refs.append(
            (time.monotonic(), round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
                                     / 2e-3))), qos)
        node.create_subscription(String, 'reference/status',
                                 lambda m: status.append((time.monotonic(), m.data)), 10)
        goal = node.create_publisher(Float64, 'goal', 10)

        def spin_until(cond, timeout: float) -> bool:
            end = time.monotonic() + timeout
            while not cond() and time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01)
            return cond()
        rows = []
        try:
            if not spin_until(lambda: len(refs) > 500 and goal.get_subscription_count(), 120):
                raise RuntimeError('the graph did not start')
            sc = load_scenario(SC)
            from rcl_interfaces.srv import SetParameters
            setp = node.create_client(SetParameters, 'trajectory_server/set_parameters')
            setp.wait_for_service(30)
            target = 0.0
            for case in ('max-accel', 'min-energy', 'explicit'):
                values = ([Parameter('alpha', value=9.0), Parameter('delta', value=1700.0)]
                          if case == 'explicit' else
                          [Parameter('alpha', value=0.0), Parameter('delta', value=0.0),
                           Parameter('rule', value=case)])
                fut = setp.call_async(SetParameters.Request(
                    parameters=[p.to_parameter_msg() for p in values]))
                spin_until(fut.done, 30)
                for _ in range(args.goals):
                    start, target = target, 1.0 - target
                    t = time.perf_counter()
                    if case != 'explicit':
                        design_move(sc.platform, sc.payload, 0.0, target - start, 1.0, case)
                    design_s = time.perf_counter() - t if case != 'explicit' else 0.0
                    n_status, n_refs = len(status), len(refs)
                    sent = time.monotonic()
                    goal.publish(Float64(data=target))
                    if not spin_until(lambda: len(status) > n_status, 60):
                        raise RuntimeError(f'no answer to the goal ({case})')
                    answered, text = status[-1]
                    spin_until(lambda: False, 1.5)            # the 1 s move, then rest
                    ks = [k for w, k in refs[n_refs:] if w <= answered + 0.01]
                    gap = int(max(np.diff(ks))) if len(ks) > 1 else 0
                    rows.append({'case': case, 'answer_s': answered - sent,
                                 'design_s': design_s, 'max_gap_samples': gap,
                                 'accepted': text.startswith('accepted')})
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
            stop_all(procs)
    summary = {}
    for case in ('max-accel', 'min-energy', 'explicit'):
        rs = [r for r in rows if r['case'] == case]
        summary[case] = {k: float(np.median([r[k] for r in rs]))
                         for k in ('answer_s', 'design_s', 'max_gap_samples')}
        summary[case]['accepted'] = all(r['accepted'] for r in rs)
    if args.json:
        print(json.dumps({'rows': rows, 'median': summary}, indent=1))
    else:
        print(f'{"case":<12}{"goal->answer s":>16}{"design s (here)":>17}'
              f'{"max ref gap":>13}  accepted')
        for case, m in summary.items():
            print(f'{case:<12}{m["answer_s"]:>16.3f}{m["design_s"]:>17.3f}'
                  f'{m["max_gap_samples"]:>13.0f}  {m["accepted"]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
