"""``flexarm run | launch | param``: ros2cli's uses on machines without it."""

from __future__ import annotations

import argparse
import importlib
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

import yaml

NODES = {
    'plant_sim': 'flexarm_ros.nodes.plant_sim:main',
    'hardware_bridge': 'flexarm_ros.nodes.hardware_bridge:main',
    'strain_torque_estimator': 'flexarm_ros.nodes.strain_torque_estimator:main',
    'payload_estimator': 'flexarm_ros.nodes.payload_estimator:main',
    'trajectory_server': 'flexarm_ros.nodes.trajectory_server:main',
    'open_loop_controller': 'flexarm_ros.nodes.controller:open_loop_main',
    'pid_controller': 'flexarm_ros.nodes.controller:pid_main',
    'robust_controller': 'flexarm_ros.nodes.controller:robust_main',
    'adaptive_controller': 'flexarm_ros.nodes.controller:adaptive_main',
    'wave_controller': 'flexarm_ros.nodes.controller:wave_main',
    'recorder': 'flexarm_ros.nodes.recorder:main',
}


def _entry(name: str) -> Any:
    if name not in NODES:
        raise SystemExit(f'flexarm run: unknown node {name!r} (known: {", ".join(NODES)})')
    mod, func = NODES[name].split(':')
    return getattr(importlib.import_module(mod), func)


def _run(args: argparse.Namespace) -> int:
    return int(_entry(args.node)([sys.argv[0]] + list(args.ros_args)) or 0)


def node_command(spec: dict[str, Any], namespace: str) -> list[str]:
    """Command line of one node of a launch description."""
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'run', spec['node'], '--ros-args',
           '-r', f'__ns:={spec.get("namespace", namespace)}']
    if 'name' in spec:
        cmd += ['-r', f'__node:={spec["name"]}']
    for key, value in (spec.get('parameters') or {}).items():
        cmd += ['-p', f'{key}:={yaml.safe_dump(value, default_flow_style=True).strip()}'
                .replace('\n...', '')]
    for pf in spec.get('params_files') or []:
        cmd += ['--params-file', str(pf)]
    return cmd


def _launch(args: argparse.Namespace) -> int:
    desc = yaml.safe_load(Path(args.file).read_text())
    if not isinstance(desc, dict) or 'nodes' not in desc:
        print(f'flexarm launch: {args.file}: expected a mapping with a nodes list',
              file=sys.stderr)
        return 2
    ns = desc.get('namespace', '/flexarm')
    specs = desc['nodes']
    for s in specs:
        if s.get('node') not in NODES:
            print(f'flexarm launch: {args.file}: nodes[].node: unknown node {s.get("node")!r}',
                  file=sys.stderr)
            return 2
    if args.single_process:
        return _launch_single(specs, ns, intra_process=not args.no_intra_process)
    procs = []
    main_idx = next((i for i, s in enumerate(specs) if s.get('main')), len(specs) - 1)
    try:
        for i, s in enumerate(specs):
            procs.append(subprocess.Popen(node_command(s, ns)))
        procs[main_idx].wait()
    except KeyboardInterrupt:
        pass
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 5
        for p in procs:
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
    return procs[main_idx].returncode or 0


def _launch_single(specs: list[dict[str, Any]], ns: str, intra_process: bool = True) -> int:
    """All nodes in one process and one executor (the plant drives the loop); per-sample
    topics between them go through :mod:`flexarm_ros.intra` unless ``intra_process`` is
    False."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.parameter import Parameter
    from flexarm_ros.common import flush_publishers, make_executor
    from flexarm_ros.nodes import controller, payload_estimator, plant_sim, \
        strain_torque_estimator, trajectory_server
    from flexarm_ros.nodes import hardware_bridge, recorder
    classes = {'recorder': recorder.Recorder,
               'hardware_bridge': hardware_bridge.HardwareBridge,
               'plant_sim': plant_sim.PlantSim,
               'strain_torque_estimator': strain_torque_estimator.StrainTorqueEstimator,
               'payload_estimator': payload_estimator.PayloadEstimatorNode,
               'trajectory_server': trajectory_server.TrajectoryServer}
    from flexarm_ros import intra
    rclpy.init()
    nodes = []
    if intra_process:
        intra.enable()
    try:
        executor = make_executor()
        plant = None
        for s in specs:
            params = [Parameter(k, value=v) for k, v in (s.get('parameters') or {}).items()]
            kw = {'namespace': s.get('namespace', ns), 'parameter_overrides': params}
            name = s['node']
            if name.endswith('_controller'):
                node = controller.ControllerNode(name[:-len('_controller')], **kw)
            else:
                node = classes[name](**kw)
            nodes.append(node)
            executor.add_node(node)
            if name == 'plant_sim':
                plant = node
        if plant is None:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            plant_sim._run(plant, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if rclpy.ok():
            flush_publishers(nodes)
        for n in nodes:
            close = getattr(n, 'close', None)
            if close is not None:
                close()
            n.destroy_node()
        intra.disable()
        rclpy.try_shutdown()
    return 0


def _param(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    rclpy.init()
    node = rclpy.create_node(f'flexarm_param_{os.getpid()}')
    try:
        client = AsyncParameterClient(node, args.node)
        if not client.wait_for_services(timeout_sec=args.timeout):
            print(f'flexarm param: node {args.node} not found', file=sys.stderr)
            return 2

        def wait(fut: Any) -> Any:
            rclpy.spin_until_future_complete(node, fut, timeout_sec=args.timeout)
            if not fut.done():
                raise SystemExit(f'flexarm param: {args.node} did not answer')
            return fut.result()

        if args.action == 'list':
            res = wait(client.list_parameters())
            for name in sorted(res.result.names):
                print(name)
            return 0
        if args.action == 'get':
            res = wait(client.get_parameters([args.name]))
            from rclpy.parameter import parameter_value_to_python
            print(parameter_value_to_python(res.values[0]))
            return 0
        value = yaml.safe_load(args.value)
        res = wait(client.set_parameters([Parameter(args.name, value=value)]))
        r = res.results[0]
        if not r.successful:
            print(f'Setting parameter failed: {r.reason}', file=sys.stderr)
            return 1
        print('Set parameter successful')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def register(sub: Any) -> None:
    """Add ``run``, ``launch`` and ``param`` to the ``flexarm`` parser."""
    p = sub.add_parser('run', help='run a node (like ros2 run flexarm_ros NODE)')
    p.add_argument('node', help=', '.join(NODES))
    p.add_argument('ros_args', nargs=argparse.REMAINDER, help='--ros-args ...')
    p.set_defaults(func=_run)
    q = sub.add_parser('launch', help='start a node graph from a YAML description')
    q.add_argument('file')
    q.add_argument('--single-process', action='store_true',
                   help='all nodes in one process, one executor')
    q.add_argument('--no-intra-process', action='store_true',
                   help='with --single-process: every message through DDS (default: '
                   'messages between the nodes of the process are handed over directly)')
    q.set_defaults(func=_launch)
    r = sub.add_parser('param', help='get, set or list the parameters of a running node')
    r.add_argument('action', choices=('get', 'set', 'list'))
    r.add_argument('node', help='fully qualified node name, e.g. /flexarm/robust_controller')
    r.add_argument('name', nargs='?')
    r.add_argument('value', nargs='?')
    r.add_argument('--timeout', type=float, default=5.0)
    r.set_defaults(func=_param)
