"""``flexarm trajectory feasibility|design``: chapter 3 trajectories from the command line."""

from __future__ import annotations

import argparse
import json
from typing import Any

from flexarm_core.platforms import load_platform
from flexarm_core.plotting import plot_region, plot_trajectory
from flexarm_core.trajectory import (ArmLimits, design, feasibility, PolynomialTrajectory, region,
                                     RULES)


def _limits(args: argparse.Namespace) -> tuple[Any, ArmLimits, float]:
    plat = load_platform(args.platform)
    payload = plat.payload.nominal if args.payload is None else args.payload
    if args.km in (None, 'platform'):
        km = plat.actuator.km
    elif args.km == 'thesis':
        km = plat.actuator.km_thesis
    else:
        km = float(args.km)
    return plat, ArmLimits.for_platform(plat, payload, args.vt, km), payload


def _feasibility(args: argparse.Namespace) -> int:
    plat, lim, payload = _limits(args)
    if args.alpha is not None:
        out: Any = feasibility(args.alpha, args.theta_f, args.tf, lim).as_dict()
        reg = None
    else:
        reg = region(args.theta_f, args.tf, lim, n=args.rows)
        out = [r.as_dict() for r in reg.rows]
    if args.plot:
        reg = reg or region(args.theta_f, args.tf, lim, n=60)
        plot_region(reg, args.plot, f'{plat.name}, {payload * 1e3:.2f} g, Vt = {lim.vt:g} V, '
                    f'Km = {lim.km:g}')
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        rows = [out] if isinstance(out, dict) else out
        print('     alpha    delta_min    delta_max  bounds')
        for r in rows:
            print('{alpha:10.4f} {delta_min:12.2f} {delta_max:12.2f}  {delta_min_bound} / '
                  '{delta_max_bound}'.format(**r))
    return 0


def _design(args: argparse.Namespace) -> int:
    plat, lim, payload = _limits(args)
    d = design(args.theta_f, args.tf, lim, args.rule)
    out = d.as_dict()
    out.update({'platform': plat.name, 'payload': payload, 'theta_f': args.theta_f,
                'tf': args.tf, 'vt': lim.vt, 'km': lim.km})
    if args.plot:
        plot_trajectory(PolynomialTrajectory(d.alpha, d.delta, args.theta_f, args.tf), lim,
                        args.plot, f'{args.rule}: alphaM = {d.alpha:.3f} rad/s$^2$, '
                        f'deltaM = {d.delta:.1f} rad/s$^4$')
        out['plot'] = args.plot
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f'rule {d.rule}: alpha = {d.alpha:.6g} rad/s^2, delta = {d.delta:.6g} rad/s^4, '
              f'peak voltage {d.peak_voltage:.4g} V, energy {d.energy:.4g} J '
              f'({d.energy_reading} velocity reading)')
    return 0


def register(sub: Any) -> None:
    """Add ``trajectory`` to the ``flexarm`` parser."""
    p = sub.add_parser('trajectory', help='chapter 3 trajectories: feasibility and design')
    tsub = p.add_subparsers(dest='action', required=True)
    for name, func in (('feasibility', _feasibility), ('design', _design)):
        q = tsub.add_parser(name)
        q.add_argument('--platform', default='carbon_fibre')
        q.add_argument('--payload', type=float, help='kg (default: the nominal payload)')
        q.add_argument('--theta-f', type=float, default=1.0, help='move (rad)')
        q.add_argument('--tf', type=float, default=1.0, help='duration (s)')
        q.add_argument('--vt', type=float, help='command budget (V), default 60 %% of range')
        q.add_argument('--km', help='motor constant: platform (default), thesis or N m/V')
        q.add_argument('--json', action='store_true')
        q.add_argument('--plot', metavar='FILE.png')
        if name == 'feasibility':
            q.add_argument('--alpha', type=float, help='alphaM (rad/s^2)')
            q.add_argument('--rows', type=int, default=20, help='rows of the region')
        else:
            q.add_argument('--rule', choices=RULES, default='min-energy')
        q.set_defaults(func=func)
