"""``flexarm identify BAG``: the platform file of the arm a bag recorded.

Reads ``joint_states`` (joint ``motor``), ``strain_gauge/raw`` and the applied command
(``motor_command/applied_stamped``, else ``motor_command/applied``) of a rosbag2 bag
(recorded from the rig through the bridge, from the simulated graph, or written by
``flexarm simulate --bag``), fits the single-mass arm
(:func:`flexarm_core.identification.identify`) and prints every value with its standard
error, the fit quality and the warnings; ``--out`` writes a platform YAML that every
command and node accepts.  Exit 2 on a bag that cannot be read or lacks a topic (named),
or a record the fit cannot use.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any

import numpy as np
import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.identification import BEAMS, ExperimentData, MAX_REPLAYS, REPLAYS

TOPICS = ('joint_states', 'strain_gauge/raw', 'motor_command/applied_stamped')
"""The topics identification reads (relative to the bag's namespace)."""
UNSTAMPED = 'motor_command/applied'
"""The applied command without a stamp: read (by bag time) when a bag lacks the stamped one."""
MAX_UNKNOWN = 0.01
"""Above this fraction of samples without their stamped command, a note says so."""


def experiment_from_bag(path: str | Path) -> tuple[ExperimentData, dict[str, str], list[str]]:
    """The experiment of a bag, the bag's custom metadata and notes on the command's timing.

    Encoder and gauge samples are joined on their header stamps.  The command of sample k
    is what drove the arm over [t_k, t_k + T): ``motor_command/applied_stamped`` (the rig's
    own report through the bridge, the simulator's record) joined on the same stamps; a
    sample whose stamped command was not recorded keeps the one before it (counted in a
    note above 1 %).  A bag without that topic falls back to ``motor_command/applied``
    (std_msgs/Float64, no stamp) matched by bag time: sample k gets the last command the
    bag received before sample k + 1, which is right only when every command reached the
    arm within its sample (a note says so).
    """
    from flexarm_ros.cli.bag import read_bag
    data, custom = read_bag(path)
    notes: list[str] = []
    for topic in TOPICS[:2]:
        if topic not in data:
            raise ConfigError(f'topic {topic} missing (identification reads '
                              f'{", ".join(TOPICS)})', str(path), topic)
    stamped = 'motor_effort' in data.get(TOPICS[2], {})
    if not stamped and UNSTAMPED not in data:
        raise ConfigError(f'no applied command: neither {TOPICS[2]} (joint motor, effort in '
                          f'V) nor {UNSTAMPED}', str(path), TOPICS[2])
    js, raw = data[TOPICS[0]], data[TOPICS[1]]
    if 'motor' not in js:
        raise ConfigError('no joint named motor', str(path), 'joint_states')
    t_js = np.round(js['t'] * 1e9).astype(np.int64)
    t_raw = np.round(raw['t'] * 1e9).astype(np.int64)
    common, i_js, i_raw = np.intersect1d(t_js, t_raw, return_indices=True)
    if len(common) < 200:
        raise ConfigError(f'only {len(common)} samples carry both an encoder angle and a '
                          'gauge voltage', str(path), 'strain_gauge/raw')
    if stamped:
        cmd = data[TOPICS[2]]
        t_cmd = np.round(cmd['t'] * 1e9).astype(np.int64)
        order = np.argsort(t_cmd, kind='stable')
        t_cmd, volts = t_cmd[order], np.asarray(cmd['motor_effort'], dtype=float)[order]
        # the stamped command in force at each sample: the newest stamped at or before it
        idx = np.searchsorted(t_cmd, common, side='right') - 1
        exact = (idx >= 0) & (t_cmd[np.clip(idx, 0, None)] == common)
        v = np.where(idx >= 0, volts[np.clip(idx, 0, None)], 0.0)
        unknown = 1.0 - float(np.mean(exact))
        if unknown > MAX_UNKNOWN:
            notes.append(f'{unknown:.1%} of the samples have no stamped applied command in '
                         'the bag (each keeps the one before it)')
    else:
        cmd = data[UNSTAMPED]
        n_cmd = len(cmd['data'])
        if n_cmd == 0:
            raise ConfigError('no command in the bag', str(path), UNSTAMPED)
        notes.append(f'no {TOPICS[2]} in the bag: commands placed by the time the bag '
                     'received them (wrong by a sample wherever one reached the arm late)')
        # by bag time: sample k gets the last command the bag received before sample k + 1
        # (offline bags stamp both at t_k; a recorder stamps its receive time, and the
        # command answering sample k arrives after it and before sample k + 1 when the loop
        # keeps up)
        bag_js = js['bag_t'][i_js]
        nxt = np.concatenate([bag_js[1:], [np.inf]])
        idx = np.searchsorted(cmd['bag_t'], nxt, side='left') - 1
        v = np.where(idx >= 0, cmd['data'][np.clip(idx, 0, n_cmd - 1)], 0.0)
    exp = ExperimentData(t=common * 1e-9, theta_m=js['motor'][i_js],
                         gauge=raw['torque'][i_raw], command=np.asarray(v, dtype=float))
    return exp, custom, notes


def _base_platform(args: argparse.Namespace, custom: dict[str, str]) -> Any:
    from flexarm_core.platforms import load_platform
    if args.platform:
        return load_platform(args.platform)
    if custom.get('flexarm.scenario'):
        from flexarm_core.scenario import load_scenario
        overrides = json.loads(custom.get('flexarm.overrides', '[]'))
        return load_scenario(custom['flexarm.scenario'], overrides).platform
    raise ConfigError('the bag names no scenario: give the base platform (nr, link length, '
                      'sensors, and km unless --payload)', key='--platform')


def _identify(args: argparse.Namespace) -> int:
    from flexarm_core.identification import identified_platform, identify
    from flexarm_ros.cli.bag import BagError
    if not 0 <= args.replays <= MAX_REPLAYS:       # refused before the bag is read
        raise ConfigError(f'must be an integer in [0, {MAX_REPLAYS}], got {args.replays}',
                          key='--replays')
    if args.out:
        out = Path(args.out)
        if out.suffix not in ('.yaml', '.yml'):
            raise ConfigError(f'a platform file ends in .yaml, got {out.name!r}', key='--out')
        if not out.parent.is_dir():
            raise ConfigError(f'directory {out.parent} does not exist', key='--out')
        if out.exists() and not args.force:
            raise ConfigError(f'{out} exists (give --force to overwrite it)', key='--out')
    try:
        exp, custom, notes = experiment_from_bag(args.bag)
    except BagError as exc:
        raise ConfigError(str(exc)) from None
    base = _base_platform(args, custom)
    res = identify(exp, base, payload=args.payload, damping_mode=args.damping_mode,
                   max_delay=args.max_delay, beam=args.beam, replays=args.replays)
    res.warnings.extend(notes)
    report = res.as_dict()
    if args.out:
        bad = [k for k in ('jm', 'stiffness', 'payload', 'km') if not res.values[k].value > 0]
        if bad:
            raise ConfigError(f'{", ".join(bad)} came out non-positive: the fit does not '
                              'describe this record (see the warnings); no platform file '
                              'written', args.bag, '--out')
        if res.fit['motor'].get('delay_beyond_limit'):
            raise ConfigError(f'the command delay is longer than {args.max_delay} samples (the '
                              'motor fit still improves one sample further): raise it; no '
                              'platform file written', key='--max-delay')
        out = Path(args.out)
        name = args.name or out.stem
        doc = identified_platform(res, name, f'flexarm identify {Path(args.bag).name}')
        text = (f'# {name}: identified from {args.bag} by flexarm identify (anchor: '
                f'{res.anchor});\n# the identification section keeps each value with its '
                'standard error\n') + yaml.safe_dump(doc, sort_keys=False)
        from flexarm_core.platforms import platform_from_dict
        platform_from_dict(yaml.safe_load(text), str(out))      # what we write must load
        out.write_text(text)
        report['out'] = str(out)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        units = {'natural_frequency': 'rad/s', 'damping_ratio': '', 'damping': '1/s',
                 'stiffness': 'N m/rad', 'payload': 'kg', 'effective_payload': 'kg',
                 'jm': 'kg m^2', 'nu': 'N m s',
                 'coulomb': 'N m', 'km': 'N m/V', 'gauge_gain': 'V/(N m)',
                 'gauge_per_rad': 'V/rad', 'gauge_offset': 'V'}
        print(f'{args.bag}: base platform {base.name}, anchor {res.anchor}')
        for k, u in units.items():
            e = res.values[k]
            tag = '  (given)' if e.given else ''
            parts = (f'  (A {e.std_a:.3g}, B {e.std_b:.3g})' if e.std_b is not None else '')
            print(f'  {k:18s} {e.value:12.6g} +- {e.std:9.3g} {u}{tag}{parts}')
        for name, f in res.fit.items():
            print(f"  {name} fit {f['fit_percent']:.2f} % over {f['samples']} samples, "
                  f"low-pass {f['cutoff']:.3g} Hz")
        if res.method_error is not None:
            me = res.method_error
            how = ("closed-loop, the record's own feedback explaining "
                   f"{me['feedback_explained']:.1%} of its command's fast part"
                   if me['feedback'] == 'closed' else "open-loop, the record's commands")
            print(f"  standard errors: HAC (A) and the method's own error (B) measured on "
                  f"{me['replays']} replays of the identified arm ({how}), combined in "
                  'quadrature')
        for n in res.notes:
            print(f'  note: {n}')
        for w in res.warnings:
            print(f'  warning: {w}')
        if args.out:
            print(f'  platform file: {args.out}')
    for w in res.warnings:
        print(f'flexarm identify: warning: {w}', file=sys.stderr)
    return 0


def register(sub: Any) -> None:
    """Add ``identify`` to the ``flexarm`` parser."""
    p = sub.add_parser('identify', help='identify the arm of a recorded experiment')
    p.add_argument('bag', help='rosbag2 bag directory')
    p.add_argument('--platform', help='base platform (name or YAML): nr, link length, '
                   'sensors, km (default: the platform of the scenario the bag names)')
    p.add_argument('--payload', type=float, metavar='KG',
                   help='weighed payload (kg): the anchor instead of the base km, which is '
                   'then identified')
    p.add_argument('--damping-mode', choices=('absolute', 'relative'), default='absolute',
                   help='damping term of (2.63)')
    p.add_argument('--max-delay', type=int, default=10, metavar='SAMPLES',
                   help='largest command delay to look for (default 10, at most 0.5 s in '
                   'samples)')
    p.add_argument('--replays', type=int, default=REPLAYS, metavar='N',
                   help='simulated replays of the experiment on the identified arm that '
                   f"measure the method's own error (type B; default {REPLAYS}, 0: the HAC "
                   'standard errors alone)')
    p.add_argument('--out', metavar='FILE.yaml', help='write the identified platform file')
    p.add_argument('--force', action='store_true', help='overwrite an existing --out file')
    p.add_argument('--beam', choices=BEAMS, default=BEAMS[0],
                   help="the beam's mass: distributed (a real arm, default: payload is the "
                        'tip mass, corrected for the beam of the base platform) or massless '
                        '(the single-mass model (2.41): payload is the effective one, as a '
                        'simulated single-mass plant has it)')
    p.add_argument('--name', help='platform name in --out (default: the file stem)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.set_defaults(func=_identify)
