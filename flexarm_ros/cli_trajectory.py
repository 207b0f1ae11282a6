"""``flexarm trajectory feasibility|design``: chapter 3 trajectories from the command line."""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from flexarm_core.platforms import load_platform
from flexarm_core.trajectory import (ArmLimits, delta_lower_bounds, design, feasibility,
                                     PolynomialTrajectory, region, RULES, voltage)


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


def plot_region(reg: Any, path: str, title: str) -> None:
    """Feasibility region with the kinematic bounds and the command bound (Fig. 3.7)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 5))
    bb = 4 * reg.theta_f / reg.t_f ** 2
    al = np.linspace(bb * 1.02, max(reg.alpha_high, reg.limits.alpha_material) * 1.05, 300)
    names = list(delta_lower_bounds(al[-1], reg.theta_f, reg.t_f))
    for name in names:
        vals = [delta_lower_bounds(a, reg.theta_f, reg.t_f).get(name, np.nan) for a in al]
        ax.plot(al, vals, lw=1, label=name)
    ra = [r.alpha for r in reg.rows]
    ax.fill_between(ra, [r.delta_min for r in reg.rows], [r.delta_max for r in reg.rows],
                    color='tab:green', alpha=0.3, label='feasible region')
    ax.plot(ra, [r.delta_max for r in reg.rows], 'k-', lw=2, label='(3.27) command budget Vt')
    ax.axvline(bb, color='gray', ls=':', label='(3.23) bang-bang asymptote')
    ax.axvline(reg.limits.alpha_material, color='tab:red', ls='--',
               label='(3.26) material limit')
    for (a, d), lab in ((reg.corner_low(), 'min accel'), (reg.corner_high(), 'max accel')):
        ax.plot(a, d, 'o', color='k')
        ax.annotate(f'{lab}\n({a:.2f}, {d:.0f})', (a, d), textcoords='offset points',
                    xytext=(5, 5), fontsize=8)
    ax.set_ylim(0, 1.5 * max(r.delta_max for r in reg.rows))
    ax.set_xlabel(r'$\alpha_M$ (rad/s$^2$)')
    ax.set_ylabel(r'$\delta_M$ (rad/s$^4$)')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc='upper right')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_trajectory(traj: PolynomialTrajectory, lim: ArmLimits, path: str, title: str) -> None:
    """Position..snap and the command (3.27) along the trajectory (Figs. 3.8-3.12)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = np.linspace(traj.t0, traj.end_time, 2000)
    d = traj.derivatives(t)
    labels = ['position (rad)', 'velocity (rad/s)', 'acceleration (rad/s$^2$)',
              'jerk (rad/s$^3$)', 'snap (rad/s$^4$)']
    fig, axes = plt.subplots(6, 1, figsize=(8, 11), sharex=True)
    for k in range(5):
        axes[k].plot(t, d[:, k])
        axes[k].set_ylabel(labels[k], fontsize=8)
    axes[5].plot(t, voltage(traj, lim, t), color='tab:red')
    axes[5].axhline(lim.vt, color='k', ls=':', lw=1)
    axes[5].axhline(-lim.vt, color='k', ls=':', lw=1)
    axes[5].set_ylabel('V (3.27) (V)', fontsize=8)
    axes[5].set_xlabel('time (s)')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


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
