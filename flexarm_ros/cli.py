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
from typing import Any, Callable

from flexarm_core.errors import FlexarmError

COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {}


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
        from flexarm_ros.sim_bag import write_bag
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``flexarm``."""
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
    for register in _extra_parsers():
        register(sub)
    return parser


def _extra_parsers() -> list[Callable[[Any], None]]:
    from flexarm_ros import (cli_bag, cli_deadline, cli_graph, cli_identify, cli_rig,
                             cli_robust, cli_ros, cli_shaper, cli_sweep, cli_trajectory, compare,
                             demo, reproduce)
    return [cli_trajectory.register, cli_robust.register, cli_shaper.register, cli_ros.register,
            cli_graph.register, cli_bag.register, cli_rig.register, demo.register,
            reproduce.register, compare.register, cli_sweep.register, cli_identify.register,
            cli_deadline.register]


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``flexarm``."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except FlexarmError as exc:
        print(f'flexarm {args.command}: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
