"""The ``flexarm`` command: the same uses as ros2cli on machines without it.

``flexarm simulate SCENARIO [--set KEY=VALUE ...] [--json] [--plot FILE.png] [--bag OUT]``
runs a scenario offline (no ROS); ``flexarm trajectory feasibility|design`` designs the chapter 3
trajectories.  Exit status 0 on success, 2 on a refused input or an infeasible request (the
message names the file, the key or the constraint and the bound), nothing partial printed.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from flexarm_core.errors import FlexarmError


def _simulate(args: argparse.Namespace) -> int:
    from flexarm_core.metrics import to_jsonable
    from flexarm_core.scenario import load_scenario
    sc = load_scenario(args.scenario, args.set)
    result, metrics = sc.run()
    report: dict[str, Any] = {
        'scenario': sc.name, 'platform': sc.platform.name, 'payload': sc.payload,
        'model': result.info['model'], 'controller': result.info['controller'],
        'inner_loop': result.info['inner_loop'], 'sample_time': sc.sample_time,
        'duration': sc.duration, 'batch': sc.batch,
    }
    report.update(to_jsonable(metrics))
    if args.plot:
        from flexarm_core.plotting import plot_result
        report['plot'] = str(plot_result(result, args.plot))
    if args.bag:
        from flexarm_ros.bag.sim import write_bag
        report['bag'] = args.bag
        report['bag_messages'] = write_bag(result, sc, args.bag, overrides=args.set)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        units = {'overshoot': '(fraction)', 'settling_time': 's', 'steady_state_error': 'rad',
                 'residual_vibration': 'rad', 'max_tracking_error': 'rad',
                 'peak_voltage': 'V', 'energy': 'J'}
        print(f"{report['scenario']}: {report['platform']}, payload {sc.payload:g} kg, "
              f"{report['model']} model, {report['controller']} controller")
        for k, u in units.items():
            v = report[k]
            txt = ', '.join(f'{x:.6g}' if x is not None else 'inf' for x in v) \
                if isinstance(v, list) else (f'{v:.6g}' if v is not None else 'inf')
            print(f'  {k:20s} {txt} {u}')
        if args.plot:
            print(f"  plot: {report['plot']}")
        if args.bag:
            print(f"  bag: {args.bag} ({sum(report['bag_messages'].values())} messages)")
    return 0


#: verb -> (module of flexarm_ros that registers it, help): a verb's module is imported only
#: when that verb runs (or its --help is asked), so ``flexarm --help`` and the ROS-free verbs
#: load neither rclpy nor scipy nor matplotlib before they need them
VERBS = {
    'trajectory': ('cli.trajectory', 'chapter 3 trajectories: feasibility and design'),
    'robust': ('cli.robust', 'chapter 4 robust controller design'),
    'shaper': ('cli.shaper', 'design an input shaper (ZV, ZVD, ZVDD, EI, SI)'),
    'run': ('cli.ros', 'run a node (like ros2 run flexarm_ros NODE)'),
    'launch': ('cli.ros', 'start a node graph from a launch file (like ros2 launch): flexarm '
               'launch [PACKAGE] FILE.launch.yaml [name:=value ...]'),
    'param': ('cli.ros', 'get, set or list the parameters of a running node'),
    'topic': ('cli.graph', 'list, echo, hz, pub (like ros2 topic)'),
    'node': ('cli.graph', 'list (like ros2 node)'),
    'service': ('cli.graph', 'call (like ros2 service)'),
    'goal': ('cli.graph', 'send a goal angle (rad) to the trajectory server and wait for its '
             'accepted/refused answer'),
    'bag': ('cli.bag', 'record or inspect rosbag2 bags'),
    'analyze': ('cli.bag', 'metrics and plots of a recorded run'),
    'rig-emulator': ('cli.rig', 'emulate the rig behind its byte protocol (for '
                     'hardware_bridge)'),
    'demo': ('cli.demo', 'the node graph, recorded, with a report'),
    'reproduce': ('cli.reproduce', "regenerate the thesis' tables and figures"),
    'compare': ('cli.compare', 'the thesis controllers against input shaping and LQR'),
    'sweep': ('cli.sweep', 'run a scenario over a grid of keys, write a CSV table'),
    'identify': ('cli.identify', 'identify the arm of a recorded experiment'),
    'urdf': ('cli.urdf', 'the URDF of an arm (for robot_state_publisher and RViz)'),
    'deadline': ('cli.deadline', "the command delay each controller's loop tolerates (the "
                 'bound of max_command_age)'),
}


def build_parser(verb: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``flexarm``.

    With ``verb`` (the first word of the command line) only that verb's module is imported
    and registered; without one (or an unknown one), every verb is listed by its help alone.
    """
    parser = argparse.ArgumentParser(prog='flexarm', description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('simulate', help='run a scenario offline (no ROS)')
    p.add_argument('scenario', nargs='?', default=None,
                   help='scenario YAML (default: config/scenarios/default.yaml)')
    p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='override a scenario field (dotted key), repeatable')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--plot', metavar='FILE.png', help='write a PNG plot')
    p.add_argument('--bag', metavar='OUT', help='write the run as a rosbag2 bag (the topics, '
                   'types and stamps the graph records)')
    p.set_defaults(func=_simulate)
    if verb in VERBS:
        import importlib
        importlib.import_module(f'flexarm_ros.{VERBS[verb][0]}').register(sub)
    elif verb is None or verb not in ('simulate',):
        for name, (_module, text) in VERBS.items():
            sub.add_parser(name, help=text, add_help=False)
    return parser


def _all_parsers() -> argparse.ArgumentParser:
    """Every verb registered (the tests that walk the whole command line)."""
    import importlib
    parser = build_parser('simulate')
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for module in dict.fromkeys(m for m, _ in VERBS.values()):
        importlib.import_module(f'flexarm_ros.{module}').register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``flexarm``."""
    words = sys.argv[1:] if argv is None else list(argv)
    verb = next((w for w in words if not w.startswith('-')), None)
    parser = build_parser(verb)
    args = parser.parse_args(words)
    try:
        return int(args.func(args))
    except FlexarmError as exc:
        print(f'flexarm {args.command}: error: {exc}', file=sys.stderr)
        return 2
