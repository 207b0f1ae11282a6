"""``flexarm shaper``: an input shaper for a given mode, or for the arm's closed-loop mode."""

from __future__ import annotations

import argparse
import json
from typing import Any

from flexarm_core.control.modes import closed_loop_mode, plant_modes_shaper
from flexarm_core.errors import ConfigError
from flexarm_core.platforms import load_platform
from flexarm_core.shaping import design_shaper, KINDS


def _shaper(args: argparse.Namespace) -> int:
    mode: dict[str, Any] | None = None
    if args.modes == 2:
        return _two_modes(args)
    if args.platform is not None:
        if args.frequency is not None:
            raise ConfigError('give --frequency/--damping or --platform/--payload, not both',
                              key='--frequency')
        plat = load_platform(args.platform)
        payload = plat.payload.nominal if args.payload is None else args.payload
        km = plat.actuator.km_thesis if args.km == 'thesis' else None
        f, z = closed_loop_mode(plat, payload, args.a, km)
        mode = {'platform': plat.name, 'payload': payload, 'a': args.a, 'frequency': f,
                'damping': z}
        damping = z if args.damping is None else args.damping
    else:
        if args.frequency is None:
            raise ConfigError('give --frequency HZ (and --damping) or --platform P',
                              key='--frequency')
        f = args.frequency
        damping = 0.0 if args.damping is None else args.damping
    sh = design_shaper(args.type, f, damping, args.vtol, args.insensitivity)
    out = sh.as_dict()
    if mode is not None:
        out['closed_loop_mode'] = mode
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    if mode is not None:
        print(f'closed-loop mode of {mode["platform"]} at {mode["payload"]:g} kg (a = '
              f'{args.a:g} s): {f:.6g} Hz, damping ratio {mode["damping"]:.4g}')
    print(f'{sh.kind} shaper for {f:.6g} Hz, damping {sh.damping:.4g}: duration '
          f'{sh.duration:.6g} s')
    for a, t in zip(sh.amplitudes, sh.times):
        print(f'  A = {a:.6f} at t = {t:.6f} s')
    return 0


def _two_modes(args: argparse.Namespace) -> int:
    """One shaper per closed-loop mode of the platform's ``--model``, convolved."""
    from flexarm_core.models.builders import build_model
    if args.platform is None or args.frequency is not None:
        raise ConfigError('--modes 2 takes both modes from --platform (and --model), not '
                          '--frequency', key='--modes')
    plat = load_platform(args.platform)
    payload = plat.payload.nominal if args.payload is None else args.payload
    km = plat.actuator.km_thesis if args.km == 'thesis' else None
    sh = plant_modes_shaper(args.type, build_model(plat, payload, {'type': args.model}), plat,
                            args.a, km, args.vtol, args.insensitivity)
    found = [(sh.frequency, sh.damping), *sh.modes]
    out = {**sh.as_dict(), 'closed_loop_modes': {
        'platform': plat.name, 'model': args.model, 'payload': payload, 'a': args.a,
        'modes': [list(m) for m in found]}}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f'{sh.kind} shaper for the {args.model} modes of {plat.name} at {payload:g} kg: '
          + ', '.join(f'{f:.6g} Hz (damping {z:.3g})' for f, z in found)
          + f'; duration {sh.duration:.6g} s, {len(sh.times)} impulses')
    for a, t in zip(sh.amplitudes, sh.times):
        print(f'  A = {a:.6f} at t = {t:.6f} s')
    return 0


def register(sub: Any) -> None:
    """Add ``shaper`` to the ``flexarm`` parser."""
    p = sub.add_parser('shaper', help='design an input shaper (ZV, ZVD, ZVDD, EI, SI)')
    p.add_argument('--type', choices=KINDS, default='zv')
    p.add_argument('--frequency', type=float, help='natural frequency of the mode (Hz)')
    p.add_argument('--damping', type=float, help='damping ratio of the mode (-)')
    p.add_argument('--vtol', type=float, default=0.05, help='EI, SI: tolerated vibration (-)')
    p.add_argument('--insensitivity', type=float, default=0.4,
                   help='SI: relative band width I, V <= vtol over f (1 -+ I/2) (-)')
    p.add_argument('--modes', type=int, choices=(1, 2), default=1,
                   help='2: one shaper per mode of --model at --platform, convolved')
    p.add_argument('--model', choices=('two_mass', 'distributed'), default='distributed',
                   help='--modes 2: the plant model whose first two modes are shaped')
    p.add_argument('--platform', help='design for the closed-loop mode of this platform')
    p.add_argument('--payload', type=float, help='kg (default: the nominal payload)')
    p.add_argument('--a', type=float, default=0.02, help='motor-loop time constant (s)')
    p.add_argument('--km', choices=('platform', 'thesis'), default='thesis',
                   help='motor constant of the motor PD design')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.set_defaults(func=_shaper)
