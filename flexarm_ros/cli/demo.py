"""``flexarm demo``: the whole node graph on the study's manoeuvre, recorded, with a report.

The demo shows vibration suppressed: its controllers are the ones the comparison study
(:mod:`flexarm_core.study.peers`, ``flexarm compare``) measures leaving a residual vibration under
1 % of the 1 rad move within 1 s of the reference's end at the demo's payloads, with the
thesis' gauge noise, and a command not dominated by that noise (its RMS above 20 Hz under
10 % of the peak command).  Part 1: carbon-fibre arm, nominal payload (60.82 g), the
chapter 3 open-loop system inversion (3.8), exact at the payload it was designed for.
Part 2: the payload changed (default 150.23 g) and the manoeuvre repeated with the chapter 6
force waves, which the payload change does not upset (the inversion would ring at
0.36 rad there).  The payload estimator runs in both.  Each part runs the nodes as separate
processes on a private ROS domain (lockstep by default, ``--realtime`` for the 500 Hz loop),
recorded by the recorder node; ``demo-output/`` receives the bags, ``metrics.json``
(flexarm analyze of each bag beside flexarm simulate of the same scenario, the residual 1 s
after the reference and the command noise measured on the run, and why the controller was
chosen: the study's figures at that payload), PNG plots and ``beam.gif``: the beam of part
2's run beside the motor PD alone.  The bags hold ``beam_visualizer``'s markers of the beam
(Foxglove draws them; ``ros2 bag play`` feeds RViz).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import subprocess
import time
from typing import Any

import numpy as np
import yaml

from flexarm_ros.graph.processes import start_node, stop_all


CHOICES = {
    'open_loop': 'open-loop inversion', 'pid': 'PD (Table 5.6 at 60.82 g)', 'robust': 'robust',
    'adaptive': 'adaptive', 'wave': 'wave (force)', 'shaped': 'shaped zv', 'lqr': 'lqr',
}
"""Demo controller -> the study's controller (the same design, the same manoeuvre)."""
RESIDUAL_BOUND = 0.01
"""rad: 1 % of the 1 rad move, 1 s after the controller's own move ends."""
NOISE_SHARE = 0.1
"""Largest command noise (RMS above 20 Hz) as a fraction of the peak command."""


def _scenario_file(out: Path, name: str, kind: str, payload: float,
                   platform: str | None) -> Path:
    from flexarm_core.study.peers import CONTROLLERS, scenario_for
    data = scenario_for(CONTROLLERS[CHOICES[kind]][1], (payload,), 1)
    data.pop('payloads')
    data.update(name=name, payload=payload, batch=1)
    if platform:
        data['platform'] = platform
    path = out / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _tidy(value: Any) -> Any:
    """Floats to 6 significant digits (no 0.8720000000000001 in the report)."""
    if isinstance(value, float):
        return float(f'{value:.6g}') if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _tidy(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_tidy(v) for v in value]
    return value


def _measured(record: Path, t_end: float) -> dict[str, float]:
    """Residual 1 s after the move ends (``t_end``) and the command noise of the record."""
    from flexarm_core.metrics import residual_vibration
    from flexarm_core.study.peers import command_noise
    rec = np.load(record)
    t, tip, cmd = rec['t'], rec['theta_t'][None, :], rec['command']
    return {'residual_after_1s': float(residual_vibration(t, tip, t_end + 1.0)[0]),
            'command_noise': float(command_noise(t, cmd)[0]),
            'peak_voltage': float(np.max(np.abs(cmd)))}


def _why(kind: str, payload: float) -> dict[str, Any]:
    """The study's figures for ``kind`` at ``payload`` (mean of its three noise seeds)."""
    from flexarm_core.study.peers import CONTROLLERS, run_study
    name = CHOICES[kind]
    res = run_study({name: CONTROLLERS[name]}, payloads=(payload,), seeds=3)
    keys = ('residual_after_1s', 'command_noise', 'peak_voltage')
    fig = {m: res.at(name, m, payload) for m in keys}
    ok = (fig['residual_after_1s'] < RESIDUAL_BOUND
          and fig['command_noise'] < NOISE_SHARE * fig['peak_voltage'])
    side = 'under' if fig['residual_after_1s'] < RESIDUAL_BOUND else 'over'
    text = (f'{name} ({res.families[name]}): the study measures '
            f"{fig['residual_after_1s']:.2g} rad of residual vibration 1 s after its move "
            f'at {payload * 1e3:.2f} g ({side} 1 % of the move) and '
            f"{fig['command_noise']:.2g} V of command noise on a {fig['peak_voltage']:.2g} V "
            'peak')
    return {'study_controller': name, 'study': fig, 'suppresses_vibration': ok, 'text': text}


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
              start('trajectory_server', sc, 'play_scenario:=true'), start(controller, sc),
              start('beam_visualizer', sc)]       # the beam's markers, into the bag
    plant = start('plant_sim', sc, f'mode:={"realtime" if realtime else "lockstep"}',
                  'wait_for_subscribers:=4', 'wait_for_command_subscribers:=2',
                  f'record_path:={out / (name + ".npz")}')
    try:
        t0, shown = time.monotonic(), 0
        while plant.poll() is None:
            time.sleep(0.5)
            if int(time.monotonic() - t0) > shown:        # a line a second, not two
                shown = int(time.monotonic() - t0)
                print(f'  {name}: running ({shown} s)', flush=True)
            if time.monotonic() - t0 > 300:
                raise RuntimeError(f'{name}: the plant did not finish in 300 s')
    finally:
        time.sleep(0.5)
        stop_all(procs + [plant])
    return bag


def beam_animation(out: Path, name: str) -> Path:
    """``beam.gif``: the graph's run of part ``name`` beside the motor PD alone.

    The controlled panel is the plant's record of the graph's run (``name.npz``); the
    uncontrolled one is ``flexarm simulate`` of the same scenario with the vibration
    controller replaced by the motor's inner PD loop alone (``motor_pd``, the same ``a``):
    the beam as the motor drives it when nothing damps the vibration.
    """
    from flexarm_core.plotting import animate_beams
    from flexarm_core.scenario import load_scenario
    scenario = out / f'{name}.yaml'
    data = yaml.safe_load(scenario.read_text())
    ctrl = data['controller']
    data['controller'] = {'type': 'motor_pd', 'a': ctrl.get('a', 0.02),
                          'km': ctrl.get('km', 'thesis'),
                          'compensate_coupling': ctrl.get('compensate_coupling', True)}
    data['name'] = f'{name}_motor_pd'
    plain = out / f'{name}_motor_pd.yaml'
    plain.write_text(yaml.safe_dump(data, sort_keys=False))
    sc = load_scenario(plain)
    res, _ = sc.run()
    rec = np.load(out / f'{name}.npz')
    payload = float(data['payload'])
    ref = sc.build_reference()
    panels = [
        {'title': 'motor PD alone (no vibration control)', 't': res.t,
         'theta_m': res.theta_m[0], 'theta_t': res.theta_t[0],
         'reference': np.array([ref.derivatives(t)[0] for t in res.t]), 'payload': payload},
        {'title': f'{ctrl["type"]} {ctrl.get("mode", "")} (the graph\'s run)'.replace('  ', ' '),
         't': rec['t'], 'theta_m': rec['theta_m'], 'theta_t': rec['theta_t'],
         'reference': np.array([ref.derivatives(t)[0] for t in rec['t']]),
         'payload': payload},
    ]
    return animate_beams(panels, sc.platform.link.length, out / 'beam.gif')


def run_demo(args: argparse.Namespace) -> int:
    """Run the two parts and write the report.

    Run the two parts and write the report (on a reserved ROS domain unless
    ``--domain`` names one).
    """
    from flexarm_ros.graph.domains import localhost_env, reserved_domain
    if args.domain is None:
        with reserved_domain() as domain:
            return _run_demo(args, localhost_env(domain))
    return _run_demo(args, localhost_env(args.domain))


def _run_demo(args: argparse.Namespace, env: dict[str, str]) -> int:
    from flexarm_core.metrics import to_jsonable
    from flexarm_core.scenario import load_scenario
    from flexarm_ros.cli.bag import analyze, plot_bag
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    parts = [(f'part1_{args.first_controller}', args.first_controller, args.payload),
             (f'part2_{args.controller}', args.controller, args.new_payload)]
    report: dict[str, Any] = {}
    for name, kind, payload in parts:
        scenario = _scenario_file(out, name, kind, payload, args.platform)
        controller = f'{kind}_controller'
        why = _why(kind, payload)
        print(f'{name}: {controller} at {payload * 1e3:.2f} g: {why["text"]}', flush=True)
        bag = _part(out, name, scenario, controller, args.realtime, env)
        metrics, missing = analyze(bag)
        sc = load_scenario(scenario)
        res, sim = sc.run()
        metrics['flexarm_simulate'] = to_jsonable(sim)
        # from the end of the controller's own move (a shaper's lasts longer than the reference)
        t_move = sc.build_reference().end_time + sc.build_controller().reference_delay()
        metrics.update(_measured(out / f'{name}.npz', t_move))
        metrics['why'] = why
        metrics['plots'] = plot_bag(bag, out)
        metrics['bag'] = str(bag)
        report[name] = _tidy(metrics)
        settle = metrics.get('settling_time')
        print(f'  {name}: residual {metrics["residual_after_1s"]:.2g} rad 1 s after its '
              f'move, settling {"never" if settle is None else f"{settle:.3g} s"}, '
              f'overshoot {metrics.get("overshoot", 0.0) * 100:.2f} %, peak '
              f'{metrics["peak_voltage"]:.3g} V, command noise {metrics["command_noise"]:.2g} '
              f'V, payload estimate {metrics.get("payload_estimate", float("nan")) * 1e3:.2f} '
              'g', flush=True)
    (out / 'metrics.json').write_text(json.dumps(report, indent=2))
    gif = beam_animation(out, parts[-1][0])
    print(f'wrote {out / "metrics.json"}, plots and {gif.name} in {out}')
    return 0


def register(sub: Any) -> None:
    """Add ``demo`` to the ``flexarm`` parser."""
    p = sub.add_parser('demo', help='the node graph, recorded, with a report')
    p.add_argument('--out', default='demo-output')
    p.add_argument('--payload', type=float, default=0.06082, help='part 1 payload (kg)')
    p.add_argument('--new-payload', type=float, default=0.15023, help='part 2 payload (kg)')
    p.add_argument('--first-controller', default='open_loop', choices=tuple(CHOICES),
                   help="controller of part 1 (the study's design of it)")
    p.add_argument('--controller', default='wave', choices=tuple(CHOICES),
                   help='controller of part 2')
    p.add_argument('--realtime', action='store_true', help='500 Hz realtime loop')
    p.add_argument('--platform', help="platform instead of carbon_fibre (the study's gains, "
                   'and Table 5.6, are for the carbon rig)')
    p.add_argument('--domain', type=int, default=None,
                   help='ROS_DOMAIN_ID (default: a free one, flexarm_ros.graph.domains)')
    p.set_defaults(func=run_demo)
