"""``flexarm demo``: the whole node graph on the default manoeuvre, recorded, with a report.

Part 1: carbon-fibre arm, nominal payload, 1 rad, robust controller, payload estimator
running.  Part 2: the payload is changed (default 150.23 g) and the manoeuvre repeated with
the adaptive controller, whose gains follow the online estimate.  Each part runs the nodes
as separate processes on a private ROS domain (lockstep by default, ``--realtime`` for the
500 Hz loop), recorded by the recorder node; ``demo-output/`` receives the bags,
``metrics.json`` (flexarm analyze of each bag beside flexarm simulate of the same scenario)
and PNG plots.
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path
import subprocess
import time
from typing import Any

import yaml

from flexarm_core.paths import config_dir
from flexarm_ros.processes import start_node, stop_all


def _scenario_file(out: Path, name: str, base: str, overrides: dict[str, Any]) -> Path:
    data = yaml.safe_load((config_dir() / 'scenarios' / base).read_text())
    data = copy.deepcopy(data)
    for k, v in overrides.items():
        data[k] = v
    data['name'] = name
    path = out / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _part(out: Path, name: str, scenario: Path, controller: str, realtime: bool,
          env: dict[str, str]) -> Path:
    bag = out / f'{name}_bag'
    if bag.exists():
        import shutil
        shutil.rmtree(bag)

    def start(node: str, *params: str) -> subprocess.Popen:
        return start_node(env, node, params)

    sc = f'scenario:={scenario}'
    procs = [start('recorder', f'bag_path:={bag}', sc)]
    time.sleep(1.0)
    procs += [start('strain_torque_estimator', sc), start('payload_estimator', sc),
              start('trajectory_server', sc, 'play_scenario:=true'), start(controller, sc)]
    plant = start('plant_sim', sc, f'mode:={"realtime" if realtime else "lockstep"}',
                  'wait_for_subscribers:=4', 'wait_for_command_subscribers:=2',
                  f'record_path:={out / (name + ".npz")}')
    try:
        t0 = time.monotonic()
        while plant.poll() is None:
            time.sleep(0.5)
            print(f'  {name}: running ({time.monotonic() - t0:.0f} s)', flush=True)
            if time.monotonic() - t0 > 300:
                raise RuntimeError(f'{name}: the plant did not finish in 300 s')
    finally:
        time.sleep(0.5)
        stop_all(procs + [plant])
    return bag


def run_demo(args: argparse.Namespace) -> int:
    """Run the two parts and write the report.

    Run the two parts and write the report (on a reserved ROS domain unless
    ``--domain`` names one).
    """
    from flexarm_ros.domains import localhost_env, reserved_domain
    if args.domain is None:
        with reserved_domain() as domain:
            return _run_demo(args, localhost_env(domain))
    return _run_demo(args, localhost_env(args.domain))


def _run_demo(args: argparse.Namespace, env: dict[str, str]) -> int:
    from flexarm_core.metrics import to_jsonable
    from flexarm_core.scenario import load_scenario
    from flexarm_ros.cli_bag import analyze, plot_bag
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    extra = {'platform': args.platform} if args.platform else {}
    parts = [
        ('part1_robust', _scenario_file(out, 'part1_robust', 'robust_carbon.yaml',
                                        {'payload': args.payload, **extra}),
         'robust_controller'),
        ('part2_adaptive', _scenario_file(out, 'part2_adaptive', 'adaptive_carbon.yaml',
                                          {'payload': args.new_payload, **extra}),
         f'{args.controller}_controller'),
    ]
    report: dict[str, Any] = {}
    for name, scenario, controller in parts:
        print(f'{name}: {controller} on {scenario.name} ...', flush=True)
        bag = _part(out, name, scenario, controller, args.realtime, env)
        metrics, missing = analyze(bag)
        res, sim = load_scenario(scenario).run()
        metrics['flexarm_simulate'] = to_jsonable(sim)
        metrics['plots'] = plot_bag(bag, out)
        metrics['bag'] = str(bag)
        report[name] = metrics
        print(f'  {name}: overshoot {metrics.get("overshoot", 0) * 100:.2f} %, settling '
              f'{metrics.get("settling_time")} s, max tracking error '
              f'{metrics.get("max_tracking_error", float("nan")):.4f} rad, payload estimate '
              f'{metrics.get("payload_estimate", float("nan")) * 1e3:.2f} g', flush=True)
    (out / 'metrics.json').write_text(json.dumps(report, indent=2))
    print(f'wrote {out / "metrics.json"} and plots in {out}')
    return 0


def register(sub: Any) -> None:
    """Add ``demo`` to the ``flexarm`` parser."""
    p = sub.add_parser('demo', help='the node graph, recorded, with a report')
    p.add_argument('--out', default='demo-output')
    p.add_argument('--payload', type=float, default=0.06082, help='part 1 payload (kg)')
    p.add_argument('--new-payload', type=float, default=0.15023, help='part 2 payload (kg)')
    p.add_argument('--controller', default='adaptive',
                   choices=('adaptive', 'robust', 'pid', 'wave', 'open_loop', 'shaped', 'lqr'),
                   help='controller of part 2')
    p.add_argument('--realtime', action='store_true', help='500 Hz realtime loop')
    p.add_argument('--platform', help='platform instead of carbon_fibre (the gains of the '
                   'demo scenarios, and Table 5.6, are for the carbon rig)')
    p.add_argument('--domain', type=int, default=None,
                   help='ROS_DOMAIN_ID (default: a free one, flexarm_ros.domains)')
    p.set_defaults(func=run_demo)
