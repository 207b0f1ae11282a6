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
from typing import Any, Sequence

import yaml

from flexarm_core.errors import ConfigError
from flexarm_ros.nodes import EXECUTABLES as NODES      # executable -> entry point


def _entry(name: str) -> Any:
    if name not in NODES:
        raise SystemExit(f'flexarm run: unknown node {name!r} (known: {", ".join(NODES)})')
    mod, func = NODES[name].split(':')
    return getattr(importlib.import_module(mod), func)


def _run(args: argparse.Namespace) -> int:
    return int(_entry(args.node)([sys.argv[0]] + list(args.ros_args)) or 0)


def executable_command(pkg: str, executable: str) -> list[str]:
    """The command line of one executable.

    What ``ros2 run PKG EXEC`` executes: ``<prefix>/lib/PKG/EXEC`` of the ament index;
    for flexarm_ros outside an ament index, this interpreter running ``flexarm run EXEC``.
    """
    if pkg == 'flexarm_ros' and executable not in NODES:
        raise ConfigError(f'flexarm_ros has no executable {executable!r} '
                          f'(known: {", ".join(NODES)})')
    try:
        from ament_index_python.packages import get_package_prefix
        prefix = Path(get_package_prefix(pkg)) if os.environ.get('AMENT_PREFIX_PATH') \
            else None
    except Exception:           # not in the index, or no ament_index_python
        prefix = None
    if prefix is not None and os.access(prefix / 'lib' / pkg / executable, os.X_OK):
        return [str(prefix / 'lib' / pkg / executable)]
    if pkg == 'flexarm_ros':
        return [sys.executable, '-m', 'flexarm_ros.cli', 'run', executable]
    raise ConfigError(f'executable {executable!r} of package {pkg!r} not found in the ament '
                      'index (AMENT_PREFIX_PATH)')


def _child_setup() -> None:
    """Prepare a child process of the launcher.

    In each child, before exec: default signal dispositions (a launcher started with
    ``&`` by a non-interactive shell has SIGINT ignored, and children would inherit it),
    and SIGTERM when the launcher dies (even by SIGKILL).
    """
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _log(label: str, text: str) -> None:
    print(f'[INFO] [{label}]: {text}', file=sys.stderr, flush=True)


def _launch_args(items: list[str]) -> tuple[str, str | None, dict[str, str]]:
    pos = [a for a in items if ':=' not in a]
    if not 1 <= len(pos) <= 2:
        raise ConfigError('flexarm launch takes FILE or PACKAGE FILE, then name:=value '
                          f'arguments; got {" ".join(items)!r}')
    overrides = dict(a.split(':=', 1) for a in items if ':=' in a)
    return pos[0], pos[1] if len(pos) == 2 else None, overrides


def _launch(args: argparse.Namespace) -> int:
    from flexarm_ros.graph.launch_file import load_launch, resolve_launch_file
    first, second, overrides = _launch_args(args.items)
    plan = load_launch(resolve_launch_file(first, second), overrides)
    cmds = [executable_command(n.pkg, n.executable) + n.ros_arguments() for n in plan.nodes]
    if args.single_process:
        return _launch_single(plan.nodes, intra_process=not args.no_intra_process)
    return run_processes([n.label for n in plan.nodes], cmds,
                         [n.shutdown_on_exit for n in plan.nodes])


def run_processes(labels: list[str], cmds: list[list[str]], shutdown_on_exit: list[bool],
                  sigterm_timeout: float = 5.0, sigkill_timeout: float = 5.0) -> int:
    """Start one process per command and end them all, as ``ros2 launch`` does.

    The launch ends when a process marked ``shutdown_on_exit`` ends, when every process has
    ended, or on SIGINT, SIGTERM or SIGHUP to the launcher (handled also when it was started
    in the background with SIGINT ignored).  Ending: SIGINT to each child still running,
    SIGTERM after ``sigterm_timeout`` s, SIGKILL after ``sigkill_timeout`` s more.  Returns
    the exit status of the process that ended the launch (0 when a signal did).
    """
    stop: list[int] = []

    def on_signal(signum: int, _frame: Any) -> None:
        stop.append(signum)
    old = {sig: signal.signal(sig, on_signal)
           for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    procs: list[subprocess.Popen[bytes]] = []
    names = [f'{lab}-{i + 1}' for i, lab in enumerate(labels)]
    rc = 0
    done: set[int] = set()
    try:
        for name, cmd in zip(names, cmds):
            if stop:
                break
            procs.append(subprocess.Popen(cmd, preexec_fn=_child_setup))
            _log(name, f'process started with pid [{procs[-1].pid}]')
        while not stop and len(done) < len(procs):
            for i in _report_ended(procs, names, done):
                if shutdown_on_exit[i]:
                    rc = procs[i].returncode
                    stop.append(0)
            time.sleep(0.05)
    finally:
        if stop and stop[0]:
            _log('launch', f'received {signal.Signals(stop[0]).name}: ending the processes')
        for sig, timeout in ((signal.SIGINT, sigterm_timeout), (signal.SIGTERM, sigkill_timeout),
                             (signal.SIGKILL, 5.0)):
            alive = [p for p in procs if p.poll() is None]
            if not alive:
                break
            for p in alive:
                if sig != signal.SIGINT:
                    _log('launch', f'pid {p.pid} still running: sending {sig.name}')
                p.send_signal(sig)
            end = time.monotonic() + timeout
            while time.monotonic() < end and any(p.poll() is None for p in alive):
                time.sleep(0.05)
        _report_ended(procs, names, done)
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return rc


def _report_ended(procs: list[subprocess.Popen[bytes]], names: list[str],
                  done: set[int]) -> list[int]:
    """Log the processes that ended since the last call; their indices."""
    ended = []
    for i, p in enumerate(procs):
        if i not in done and p.poll() is not None:
            done.add(i)
            ended.append(i)
            how = 'cleanly' if p.returncode == 0 else f'with exit code {p.returncode}'
            _log(names[i], f'process has finished {how} [pid {p.pid}]')
    return ended


def _launch_single(specs: Sequence[Any], intra_process: bool = True) -> int:
    """All nodes in one process and one executor, as the ``container`` executable runs them.

    Per-sample topics between them go through :mod:`flexarm_ros.graph.intra` unless
    ``intra_process`` is False.  Each node gets its own ``--ros-args`` (name, namespace,
    parameters and params files, remaps), as in a component container.
    """
    import rclpy
    from flexarm_ros.nodes.container import run_nodes
    rclpy.init()
    try:
        return run_nodes(specs, intra_process)
    finally:
        rclpy.try_shutdown()


def parameter_value(text: str) -> Any:
    """A ``ros2 param set`` value: the text read as YAML (ros2cli's rule).

    A bool, int, float or string stays that type (so ``7`` is an integer and is refused by
    a double parameter, as ros2 says); a list of one type is that array type; anything else
    (mixed lists, mappings, text that is not YAML) is the text itself, as a string.
    """
    from rcl_interfaces.msg import ParameterType, ParameterValue
    value = ParameterValue()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = text
    kinds = ((bool, ParameterType.PARAMETER_BOOL, 'bool_value'),
             (int, ParameterType.PARAMETER_INTEGER, 'integer_value'),
             (float, ParameterType.PARAMETER_DOUBLE, 'double_value'),
             (str, ParameterType.PARAMETER_STRING, 'string_value'))
    arrays = {bool: (ParameterType.PARAMETER_BOOL_ARRAY, 'bool_array_value'),
              int: (ParameterType.PARAMETER_INTEGER_ARRAY, 'integer_array_value'),
              float: (ParameterType.PARAMETER_DOUBLE_ARRAY, 'double_array_value'),
              str: (ParameterType.PARAMETER_STRING_ARRAY, 'string_array_value')}
    for py, kind, attr in kinds:
        if type(data) is py:
            value.type = kind
            setattr(value, attr, data)
            return value
    if isinstance(data, list) and data:
        for py, (kind, attr) in arrays.items():
            if all(type(x) is py for x in data):
                value.type = kind
                setattr(value, attr, data)
                return value
    value.type = ParameterType.PARAMETER_STRING
    value.string_value = text
    return value


def _param(args: argparse.Namespace) -> int:
    import rclpy
    from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    if args.action in ('get', 'set') and not args.name:
        print(f'flexarm param {args.action}: a parameter name is required', file=sys.stderr)
        return 2
    if args.action == 'set' and args.value is None:
        print('flexarm param set: a value is required', file=sys.stderr)
        return 2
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

        names = sorted(wait(client.list_parameters()).result.names)
        if args.action == 'list':
            for name in names:
                print(f'  {name}')
            return 0
        if args.action == 'get':
            res = wait(client.get_parameters([args.name]))
            if not res.values or res.values[0].type == ParameterType.PARAMETER_NOT_SET:
                print(f'flexarm param get: {args.node} has no parameter {args.name!r} '
                      f'(it has: {", ".join(names)})', file=sys.stderr)
                return 1
            value = parameter_value_to_python(res.values[0])
            kind = {bool: 'Boolean', int: 'Integer', float: 'Double', str: 'String'}.get(
                type(value), 'Array')
            print(f'{kind} value is: {value}')
            return 0
        cli = node.create_client(SetParameters, f'{args.node}/set_parameters')
        req = SetParameters.Request()
        req.parameters = [ParameterMsg(name=args.name, value=parameter_value(args.value))]
        r = wait(cli.call_async(req)).results[0]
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
    q = sub.add_parser('launch', help='start a node graph from a launch file (like ros2 '
                       'launch): flexarm launch [PACKAGE] FILE.launch.yaml [name:=value ...]')
    q.add_argument('items', nargs='+', metavar='[PACKAGE] FILE [name:=value]')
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
    r.add_argument('--timeout', type=float, default=20.0,
                   help='seconds to find the node and for each answer (a loaded 2-core '
                   'machine can take over 5 s to discover the services of seven nodes)')
    r.set_defaults(func=_param)
