"""``flexarm bag info|record`` and ``flexarm analyze``: bags of the node graph.

``analyze`` computes the flexarm_core metrics from the bag's messages:
``ground_truth/joint_states`` (tip and motor angles), ``reference``,
``motor_command/applied`` (V), ``coupling_torque`` and ``payload``; a missing topic is named
and the metrics that need it are left out; a corrupt bag is an error (exit 2).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any

import numpy as np
import yaml

NEEDED = {
    'ground_truth/joint_states': ('overshoot', 'settling_time', 'steady_state_error',
                                  'residual_vibration', 'max_tracking_error'),
    'reference': ('max_tracking_error', 'overshoot', 'settling_time'),
    'motor_command/applied': ('peak_voltage', 'energy'),
    'payload': ('payload_estimate', 'payload_time'),
}


class BagError(Exception):
    """The bag cannot be read."""


def read_bag(path: str | Path) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """Decode the flexarm topics of a bag: {relative topic: {'t': ..., fields...}}."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    p = Path(path)
    try:
        reader = Reader(p)
        reader.open()
    except Exception as exc:                          # rosbags raises several types
        raise BagError(f'{p}: not a readable rosbag2 bag ({exc})') from None
    custom: dict[str, str] = {}
    meta = p / 'metadata.yaml'
    if meta.exists():
        info = yaml.safe_load(meta.read_text()).get('rosbag2_bagfile_information', {})
        custom = info.get('custom_data') or {}
    data: dict[str, dict[str, list[Any]]] = {}
    try:
        for conn, stamp, raw in reader.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            rel = conn.topic.split('/', 2)[-1] if conn.topic.count('/') >= 2 else \
                conn.topic.lstrip('/')
            d = data.setdefault(rel, {'bag_t': []})
            d['bag_t'].append(stamp * 1e-9)
            if conn.msgtype == 'sensor_msgs/msg/JointState':
                d.setdefault('t', []).append(msg.header.stamp.sec
                                             + msg.header.stamp.nanosec * 1e-9)
                for name, pos in zip(msg.name, msg.position):
                    d.setdefault(name, []).append(pos)
                for name, vel in zip(msg.name, msg.velocity):
                    d.setdefault(name + '_velocity', []).append(vel)
                for name, eff in zip(msg.name, msg.effort):
                    d.setdefault(name + '_effort', []).append(eff)
            elif conn.msgtype == 'geometry_msgs/msg/WrenchStamped':
                d.setdefault('t', []).append(msg.header.stamp.sec
                                             + msg.header.stamp.nanosec * 1e-9)
                d.setdefault('torque', []).append(msg.wrench.torque.z)
            elif conn.msgtype == 'std_msgs/msg/Float64':
                d.setdefault('data', []).append(msg.data)
    except Exception as exc:
        raise BagError(f'{p}: corrupt bag ({exc})') from None
    finally:
        reader.close()
    out = {k: {f: np.asarray(v) for f, v in d.items()} for k, d in data.items()}
    for d in out.values():                 # a repeated sample (the lockstep start) counts once
        if 't' in d:
            n = len(d['t'])
            keep = np.sort(np.unique(d['t'], return_index=True)[1])
            if len(keep) < n:
                for f, v in d.items():
                    if len(v) == n:
                        d[f] = v[keep]
    return out, custom


def analyze(path: str | Path, platform: str | None = None) -> tuple[dict[str, Any], list[str]]:
    """Metrics of a recorded run and the list of missing topics."""
    from flexarm_core.metrics import compute_metrics, to_jsonable
    data, custom = read_bag(path)
    missing = [t for t in NEEDED if t not in data]
    out: dict[str, Any] = {'missing_topics': missing,
                           'counts': {k: int(len(v['bag_t'])) for k, v in data.items()}}
    plat = None
    if custom.get('flexarm.scenario'):
        from flexarm_core.scenario import load_scenario
        try:
            plat = load_scenario(custom['flexarm.scenario'],
                                 json.loads(custom.get('flexarm.overrides', '[]'))).platform
        except Exception:
            plat = None
    if plat is None:
        from flexarm_core.platforms import load_platform
        plat = load_platform(platform or 'carbon_fibre')
    gt = data.get('ground_truth/joint_states')
    ref = data.get('reference')
    cmd = data.get('motor_command/applied')
    if gt is not None:
        t = gt['t'] - gt['t'][0]
        tip = gt['tip'][None, :]
        n = len(t)
        if ref is not None and len(ref['tip']) >= n:
            r = ref['tip'][:n]
        else:
            r = np.full(n, gt['tip'][-1])
        v = cmd['data'][:n] if cmd is not None and len(cmd['data']) >= n else np.zeros(n)
        omega = gt['motor_velocity'] if 'motor_velocity' in gt else np.gradient(gt['motor'], t)
        moving = np.nonzero(np.abs(np.diff(r)) > 1e-12)[0]
        t_end = t[moving[-1] + 1] if len(moving) else 0.0
        m = compute_metrics(t, tip, r[None, :], v[None, :], omega[None, :], float(r[-1]),
                            float(r[0]), float(t_end), plat.actuator.torque_gain)
        if cmd is None:
            m.pop('peak_voltage'), m.pop('energy')
        if ref is None:
            m.pop('max_tracking_error')
        out.update(to_jsonable(m))
    pay = data.get('payload')
    if pay is not None and len(pay['data']):
        out['payload_estimate'] = float(pay['data'][-1])
        if gt is not None:
            out['payload_time'] = float(pay['bag_t'][0] - gt['bag_t'][0])
    return out, missing


def plot_bag(path: str | Path, outdir: str | Path) -> list[str]:
    """PNG plots of a recorded run (angles, deflection, torque, command, payload)."""
    from flexarm_core.plotting import pyplot
    plt = pyplot()
    data, _ = read_bag(path)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    gt = data.get('ground_truth/joint_states')
    if gt is not None:
        t = gt['t'] - gt['t'][0]
        fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
        ref = data.get('reference')
        if ref is not None:
            n = min(len(t), len(ref['tip']))
            axes[0].plot(t[:n], ref['tip'][:n], 'k--', lw=1, label='reference (tip)')
        axes[0].plot(t, gt['motor'], label='motor angle')
        axes[0].plot(t, gt['tip'], label='tip angle')
        axes[0].set_ylabel('angle (rad)')
        axes[0].legend(fontsize=8)
        axes[1].plot(t, gt['tip'] - gt['motor'], color='tab:purple')
        axes[1].set_ylabel('deflection (rad)')
        g = data.get('coupling_torque')
        if g is not None:
            axes[2].plot(g['t'] - gt['t'][0], g['torque'], lw=0.8, label='measured')
            axes[2].legend(fontsize=8)
        axes[2].set_ylabel('coupling torque (N m)')
        cmd = data.get('motor_command/applied')
        if cmd is not None:
            axes[3].plot(t[:len(cmd['data'])], cmd['data'][:len(t)], color='tab:red')
        axes[3].set_ylabel('command (V)')
        axes[3].set_xlabel('time (s)')
        for a in axes:
            a.grid(True, alpha=0.3)
        fig.suptitle(f'{Path(path).name}: recorded run')
        fig.tight_layout()
        f = out / f'{Path(path).name}_run.png'
        fig.savefig(f, dpi=100)
        plt.close(fig)
        files.append(str(f))
    std = data.get('payload/std')
    if std is not None and len(std['data']):
        fig, ax = plt.subplots(figsize=(8, 3))
        ax.semilogy(std['bag_t'] - std['bag_t'][0], np.abs(std['data']) + 1e-12)
        pay = data.get('payload')
        title = 'payload estimator window std'
        if pay is not None and len(pay['data']):
            title += f' (accepted {pay["data"][-1] * 1e3:.2f} g)'
        ax.set_title(title)
        ax.set_xlabel('time (s)')
        ax.set_ylabel('std (kg)')
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        f = out / f'{Path(path).name}_payload.png'
        fig.savefig(f, dpi=100)
        plt.close(fig)
        files.append(str(f))
    return files


def _info(args: argparse.Namespace) -> int:
    from rosbags.rosbag2 import Reader
    try:
        with Reader(args.bag) as reader:
            rows = [{'topic': c.topic, 'type': c.msgtype, 'count': c.msgcount}
                    for c in reader.connections]
            dur = reader.duration * 1e-9
            storage = type(reader.storage).__name__
    except Exception as exc:
        print(f'flexarm bag info: {args.bag}: not a readable bag ({exc})', file=sys.stderr)
        return 2
    for r in rows:
        r['rate_hz'] = r['count'] / dur if dur > 0 else 0.0
    if args.json:
        print(json.dumps({'duration_s': dur, 'storage': storage, 'topics': rows}, indent=2))
    else:
        print(f'{args.bag}: {dur:.3f} s, {storage}')
        for r in rows:
            print(f"  {r['topic']:40s} {r['type']:34s} {r['count']:7d}  {r['rate_hz']:8.1f} Hz")
    return 0


def _analyze(args: argparse.Namespace) -> int:
    try:
        out, missing = analyze(args.bag, args.platform)
        if args.plot:
            out['plots'] = plot_bag(args.bag, args.plot)
    except BagError as exc:
        print(f'flexarm analyze: error: {exc}', file=sys.stderr)
        return 2
    for t in missing:
        print(f'flexarm analyze: topic {t} missing: skipped {", ".join(NEEDED[t])}',
              file=sys.stderr)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f'{k:22s} {v}')
    return 0


def _record(args: argparse.Namespace) -> int:
    from flexarm_ros.nodes.recorder import main
    ros_args = ['--ros-args', '-r', f'__ns:={args.namespace}', '-p', f'bag_path:={args.output}',
                '-p', f'storage:={args.storage}']
    if args.topics:
        ros_args += ['-p', 'topics:=[' + ','.join(args.topics) + ']']
    return main([sys.argv[0]] + ros_args)


def _reindex(args: argparse.Namespace) -> int:
    from flexarm_ros.bag.reindex import reindex
    rep = reindex(args.bag)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        cut = ', the last chunk was cut' if rep['truncated'] else ''
        print(f"{rep['bag']}: {rep['messages']} messages on {len(rep['topics'])} topics "
              f"rewritten ({rep['storage']}){cut}; the old files kept as "
              f"{', '.join(rep['kept'])}")
    return 0


def register(sub: Any) -> None:
    """Add ``bag`` and ``analyze`` to the ``flexarm`` parser."""
    p = sub.add_parser('bag', help='record or inspect rosbag2 bags')
    bs = p.add_subparsers(dest='action', required=True)
    i = bs.add_parser('info', help='per-topic counts and rates')
    i.add_argument('bag')
    i.add_argument('--json', action='store_true')
    i.set_defaults(func=_info)
    r = bs.add_parser('record', help='record the flexarm topics (the recorder node)')
    r.add_argument('-o', '--output', required=True)
    r.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    r.add_argument('--namespace', default='/flexarm')
    r.add_argument('-a', '--all', action='store_true',
                   help='every flexarm topic of the namespace and /clock (the default '
                   'when no topic is named)')
    r.add_argument('topics', nargs='*', help='topics relative to the namespace, or absolute '
                   'names inside it')
    r.set_defaults(func=_record)
    x = bs.add_parser('reindex', help='rebuild the metadata and index of a bag whose '
                      'recorder died (like ros2 bag reindex)')
    x.add_argument('bag')
    x.add_argument('--json', action='store_true')
    x.set_defaults(func=_reindex)
    a = sub.add_parser('analyze', help='metrics and plots of a recorded run')
    a.add_argument('bag')
    a.add_argument('--json', action='store_true')
    a.add_argument('--plot', metavar='DIR')
    a.add_argument('--platform', help='platform when the bag does not name its scenario')
    a.set_defaults(func=_analyze)
