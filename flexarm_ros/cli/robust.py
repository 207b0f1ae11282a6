"""``flexarm robust design``: (beta, mu) for a payload range, stiffness error and friction."""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from flexarm_core.control.motor import gains_from_a
from flexarm_core.control.robust import design_robust, motor_time_constants
from flexarm_core.platforms import load_platform


def _design(args: argparse.Namespace) -> int:
    plat = load_platform(args.platform)
    act = plat.actuator
    km = act.km_thesis if args.km == 'thesis' else act.km if args.km in (None, 'platform') \
        else float(args.km)
    g = gains_from_a(act.jm, act.nu, km, args.a)
    lo, hi = args.payload_range
    pairs = [motor_time_constants(act.jm, act.nu * f, km, g.kpm, g.kvm)
             for f in np.linspace(args.nu_range[0], args.nu_range[1], 5)]
    omegas = (plat.omega0(hi), plat.omega0(lo))
    d = design_robust(args.a, omegas, args.c_error, pairs, delta=args.delta)
    out: dict[str, Any] = d.as_dict()
    out.update({'platform': plat.name, 'payload_range': [lo, hi], 'nu_range': args.nu_range,
                'kpm': g.kpm, 'kvm': g.kvm, 'delta': args.delta})
    if args.json:
        print(json.dumps(out, indent=2, default=float))
    else:
        worst = out['worst_real_part']
        print(f'beta = {d.beta:.6g} s, mu = {d.mu:.6g} (a = {args.a:g} s); worst pole real '
              f'part {worst:.4g} rad/s over the set')
    return 0


def register(sub: Any) -> None:
    """Add ``robust`` to the ``flexarm`` parser."""
    p = sub.add_parser('robust', help='chapter 4 robust controller design')
    rs = p.add_subparsers(dest='action', required=True)
    q = rs.add_parser('design', help='design (beta, mu) and print the margins')
    q.add_argument('--platform', default='duraluminium_ch4')
    q.add_argument('--payload-range', nargs=2, type=float, metavar=('MIN', 'MAX'),
                   required=True, help='kg')
    q.add_argument('--c-error', type=float, default=0.1,
                   help='relative stiffness error |c_e - c|/c to tolerate')
    q.add_argument('--nu-range', nargs=2, type=float, default=[1.0, 1.0],
                   metavar=('LO', 'HI'), help='friction range as multiples of nu0')
    q.add_argument('--a', type=float, default=0.0278, help='motor-loop time constant (s)')
    q.add_argument('--delta', type=float, default=1e-4, help='(4.32) filter pole (s)')
    q.add_argument('--km', help='platform (default), thesis or N m/V')
    q.add_argument('--json', action='store_true')
    q.set_defaults(func=_design)
