"""``flexarm deadline``: the command delay each controller's loop tolerates (no ROS).

``flexarm deadline [SCENARIO ...] [--set KEY=VALUE] [--d-max N] [--json]`` prints, for each
scenario's controller on its plant, the largest command delay (samples and ms) with a
stable loop (:func:`flexarm_core.deadline.delay_margin`): the bound of the plant's and the
bridge's ``max_command_age``.  Without a scenario: the shipped controller scenarios.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

SHIPPED = ('robust_carbon', 'adaptive_carbon', 'wave_carbon', 'lqr_carbon', 'shaped_carbon',
           'ch3_inversion_digital', 'ch6_force_waves', 'default')


def _deadline(args: argparse.Namespace) -> int:
    from flexarm_core.deadline import delay_margin
    from flexarm_core.paths import config_dir
    from flexarm_core.scenario import load_scenario
    paths = args.scenario or [str(config_dir() / 'scenarios' / f'{n}.yaml') for n in SHIPPED]
    scenarios = [load_scenario(p, args.set) for p in paths]     # every file checked first
    rows = []
    for sc in scenarios:
        m = delay_margin(sc, d_max=args.d_max)
        rows.append({'scenario': sc.name, 'controller': m.controller,
                     'tolerated_delay': m.samples, 'tolerated_delay_s': m.seconds,
                     'sample_time': m.sample_time,
                     'spectral_radius': {str(d): r for d, r in m.radius.items()},
                     'text': m.describe()})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            print(f"{r['scenario']}: {r['text']}")
    return 0


def register(sub: Any) -> None:
    """Add ``deadline`` to the ``flexarm`` parser."""
    p = sub.add_parser('deadline', help="the command delay each controller's loop tolerates "
                       '(the bound of max_command_age)')
    p.add_argument('scenario', nargs='*', help='scenario YAML(s); default: the shipped ones')
    p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='override a scenario field (dotted key), repeatable')
    p.add_argument('--d-max', type=int, default=40, help='largest delay tried (samples)')
    p.add_argument('--json', action='store_true')
    p.set_defaults(func=_deadline)
