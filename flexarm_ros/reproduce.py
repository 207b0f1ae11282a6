"""``flexarm reproduce``: the thesis' main tables and figures from flexarm_core.

Writes ``<out>/chapterN.md`` (Markdown tables: thesis value, flexarm value, difference) and
PNG figures, for chapters 3 (feasibility region, trajectories, inversion), 4 (robust vs PD
vs PID across payloads), 5 (Tables 5.1, 5.2, 5.4, 5.7) and 6 (wave schemes on the nonlinear
arm).  Everything is computed here from the core (no ROS).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np


def _plt() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _table(rows: list[tuple[str, Any, Any]]) -> str:
    out = ['| quantity | thesis | flexarm | difference |', '|---|---|---|---|']
    for name, thesis, ours in rows:
        diff = ''
        if isinstance(thesis, (int, float)) and isinstance(ours, (int, float)) and thesis:
            diff = f'{(ours - thesis) / abs(thesis) * 100:+.2f} %'
        fmt = (lambda v: f'{v:.6g}' if isinstance(v, float) else str(v))
        out.append(f'| {name} | {fmt(thesis)} | {fmt(ours)} | {diff} |')
    return '\n'.join(out) + '\n'


def chapter3(out: Path) -> str:
    """Feasibility region, rules, gains, inversion."""
    from flexarm_core.control.motor import gains_from_a, gains_from_budget
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import load_scenario
    from flexarm_core.trajectory import (ArmLimits, design, feasibility, material_limit,
                                         PolynomialTrajectory, region)
    from flexarm_ros.cli_trajectory import plot_region, plot_trajectory
    p = load_platform('carbon_fibre')
    act = p.actuator
    lim = ArmLimits.for_platform(p, 0.06082, vt=1.2, km=0.226)
    reg = region(1.0, 1.0, lim, n=60)
    plot_region(reg, str(out / 'ch3_feasibility_region.png'),
                'Fig. 3.7: carbon-fibre arm, 60.82 g, Vt = 1.2 V, Km = 0.226')
    row = feasibility(9.0, 1.0, 1.0, lim)
    lo, hi = reg.corner_low(), reg.corner_high()
    g = gains_from_budget(act.jm, act.nu, 0.226, act.nr, p.link.stiffness, 0.8, 0.2)
    g2 = gains_from_a(act.jm, act.nu, 0.226, 0.02)
    tip = design(1.0, 1.0, lim, 'min-energy')
    mot = design(1.0, 1.0, lim, 'min-energy-motor')
    centre = design(1.0, 1.0, lim, 'centre')
    snap = design(1.0, 1.0, lim, 'min-snap')
    for rule in ('min-accel', 'max-accel', 'centre'):
        d = design(1.0, 1.0, lim, rule)
        plot_trajectory(PolynomialTrajectory(d.alpha, d.delta, 1.0, 1.0), lim,
                        str(out / f'ch3_trajectory_{rule}.png'),
                        f'{rule}: ({d.alpha:.3f}, {d.delta:.1f})')
    rows = [('Kpm (Vp = 0.8 V, dθ = 0.2 rad) (3.14)', 3.86, g.kpm),
            ('Kvm (3.14)', 0.0639, g.kvm), ('a (3.14)', 0.00888, g.a),
            ('Kpm at a = 0.02 (3.4)', 0.760, g2.kpm), ('Kvm at a = 0.02 (3.4)', 0.0258, g2.kvm),
            ('deltaM min at alphaM = 9', 1296.0, row.delta_min),
            ('deltaM max at alphaM = 9', 1899.0, row.delta_max),
            ('max-acceleration corner alphaM', 9.69, hi[0]),
            ('max-acceleration corner deltaM', 1829.0, hi[1]),
            ('min-acceleration corner alphaM', 4.88, lo[0]),
            ('min-acceleration corner deltaM', 2401.2, lo[1]),
            ('centre rule alphaM', 7.0, centre.alpha),
            ('centre rule deltaM', 1400.0, centre.delta),
            ('lowest snap (Fig. 3.10: three bounds meet) alphaM', 8.0, snap.alpha),
            ('lowest snap deltaM', 512.0, snap.delta),
            ('material limit (3.26) (rad/s²)', 21.65, material_limit(p, 0.06082)),
            ('min-energy (tip reading) alphaM', 9.69, tip.alpha),
            ('min-energy (printed motor reading) alphaM', '-', round(mot.alpha, 3)),
            ('min-energy (printed motor reading) deltaM', '-', round(mot.delta, 1))]
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    inv_rows = []
    for inv in ('none', 'beam', 'system'):
        res, m = load_scenario('ch3_inversion', [f'controller.inversion={inv}']).run()
        ax[0].plot(res.t, res.theta_t[0], label=f'{inv} inversion')
        ax[1].plot(res.t, res.reference[:, 0] - res.theta_t[0], label=inv)
        inv_rows.append((f'{inv} inversion: max tracking error (rad)',
                         '< 2e-5' if inv == 'system' else '-',
                         float(m['max_tracking_error'][0])))
    ax[0].plot(res.t, res.reference[:, 0], 'k--', lw=1, label='reference')
    ax[0].set_ylabel('tip angle (rad)')
    ax[1].set_ylabel('error (rad)')
    ax[1].set_xlabel('time (s)')
    ax[0].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle('Fig. 3.13-3.14: inversion on the single-mass plant, (9, 1600) trajectory')
    fig.tight_layout()
    fig.savefig(out / 'ch3_inversion.png', dpi=100)
    plt.close(fig)
    return ('# Chapter 3\n\n' + _table(rows + inv_rows)
            + '\n![region](ch3_feasibility_region.png)\n![inversion](ch3_inversion.png)\n')


def chapter4(out: Path) -> str:
    """Robust vs PD vs PID across payloads (Figs. 4.7-4.9)."""
    from flexarm_core.control.pid import (max_real, pd_characteristic, pid_characteristic,
                                          tune_closest)
    from flexarm_core.control.robust import closed_loop_poles, dominant_poles
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import scenario_from_dict
    from flexarm_core.trajectory import delta_min
    p = load_platform('duraluminium_ch4')
    a = 0.0278
    w0n = p.omega0(3.0)
    target = dominant_poles(closed_loop_poles(a, a, 0.029, 0.89, a, w0n, 1.0, 1e-4))[0]
    kp, kv = tune_closest('pd', a, w0n, target)
    kpi = tune_closest('pid', a, w0n, target)
    ctrls = {'robust': {'type': 'robust', 'beta': 0.029, 'mu': 0.89},
             'PD': {'type': 'pid', 'kp': kp, 'kv': kv, 'tau': 1e-4},
             'PID': {'type': 'pid', 'kp': kpi[0], 'kv': kpi[1], 'ki': kpi[2], 'tau': 1e-4}}
    delta = 1.2 * delta_min(9.0, np.pi, 1.5)[0]
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    spreads = {}

    def stable(name: str, m: float) -> bool:
        w0 = p.omega0(m)
        if name == 'PD':
            return max_real(pd_characteristic(kp, kv, a, w0)) < 0
        if name == 'PID':
            return max_real(pid_characteristic(*kpi, a, w0)) < 0
        return float(np.max(closed_loop_poles(a, a, 0.029, 0.89, a, w0, 1.0, 1e-4).real)) < 0

    for ax, (name, ctrl) in zip(axes, ctrls.items()):
        tips = []
        for m in (1.0, 2.0, 3.0, 4.0, 5.0):
            sc = scenario_from_dict(dict(
                platform='duraluminium_ch4', payload=m, model={'type': 'single_mass'},
                sample_time=0.002, duration=3.0, hold='exact',
                reference=dict(type='polynomial', target=np.pi, tf=1.5, alpha=9.0,
                               delta=delta, t0=0.1),
                controller=dict(ctrl, a=a, compensate_coupling=True, inner_loop='analog'),
                sensors={'encoder': False}))
            with np.errstate(all='ignore'):
                res, _ = sc.run()
            th = res.theta_t[0]
            ax.plot(res.t, np.clip(th, -1, 5), label=f'{m:g} kg')
            if stable(name, m):          # closed-loop poles, not the look of 3 s
                tips.append(th)
        ax.plot(res.t, res.reference[:, 0], 'k--', lw=1)
        ax.set_title(name)
        ax.set_ylabel('tip (rad)')
        ax.grid(True, alpha=0.3)
        tips = np.array(tips)
        spreads[name] = (float(np.max(tips.max(0) - tips.min(0))), len(tips))
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel('time (s)')
    fig.tight_layout()
    fig.savefig(out / 'ch4_payloads.png', dpi=100)
    plt.close(fig)
    rows = [('robust dominant poles at 3 kg', '-13.88 ± 38.09j',
             f'{target.real:.2f} ± {abs(target.imag):.2f}j')]
    rows += [(f'{n}: max tip spread across the stable payloads (rad) [{k} of 5 stable]',
              '-', s) for n, (s, k) in spreads.items()]
    return '# Chapter 4\n\n' + _table(rows) + '\n![payloads](ch4_payloads.png)\n'


def chapter5(out: Path, seeds: int = 200) -> str:
    """Tables 5.1, 5.2, 5.4 and 5.7."""
    from flexarm_core.estimation import EstimatorConfig, EstimatorModel, PayloadEstimator
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import scenario_from_dict
    p = load_platform('carbon_fibre')
    payloads = [0.02134, 0.06082, 0.09982, 0.15023, 0.19992]
    rows = []
    model = EstimatorModel.single_mass(p.link.length, p.link.stiffness)
    printed = {  # the thesis' estimates (g), as printed
        'single_mass': [20.66, 59.54, 98.16, 148.16, 197.55],        # Table 5.1
        'two_mass': [23.36, 62.40, 101.85, 151.46, 200.07],          # Table 5.2
        'distributed': [23.75, 67.11, 109.48, 164.13, 217.94]}       # Table 5.4
    for plant, label, bm in (('single_mass', 'Table 5.1 (single mass, open loop)', 0.0),
                             ('two_mass', 'Table 5.2 (two-mass plant)', p.link.mass),
                             ('distributed', 'Table 5.4 (2-mode plant)', p.link.mass)):
        for m, thesis_g in zip(payloads, printed[plant]):
            spec = {'type': plant}
            if plant == 'distributed':
                spec['modes'] = 2
            sc = scenario_from_dict(dict(
                platform='carbon_fibre', km='thesis', payload=m, model=spec,
                sample_time=0.002, duration=1.0,
                reference=dict(type='ramp', target=5.0, slope=1.0),
                controller=dict(type='motor_pd', a=0.02, compensate_coupling=True),
                sensors={'encoder': False}))
            res, _ = sc.run()
            est = PayloadEstimator(model, EstimatorConfig(
                0.002, wf=10.0, beam_mass=bm,
                **({'rule': 'printed', 'window': 40} if plant == 'single_mass' else {})))
            for k in range(len(res.t)):
                st = est.update(res.measured_theta_m[:, k], res.measured_g_coup[:, k],
                                res.t[k])
            rows.append((f'{label}: {m * 1e3:.2f} g, estimate (g) [accepted at '
                         f'{st.time_accepted[0]:.3f} s; {(st.payload[0] / m - 1) * 100:+.2f} % '
                         f'of the payload]', thesis_g, round(float(st.payload[0]) * 1e3, 2)))
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=0.06082, payloads=payloads,
        batch=seeds, model={'type': 'single_mass'}, sample_time=0.002, duration=4.0,
        v_max=20.0, reference=dict(type='step', target=1.0),
        controller=dict(type='adaptive', a=0.02, compensate_coupling=True,
                        estimator=dict(model='single_mass', wf=10.0)),
        noise={'strain_variance': 1e-5, 'seed': 11}))
    res, metrics = sc.run()
    pl = np.array(sc.run_payloads())
    acc = res.logs['payload'][:, -1]
    for m, thesis_g in zip(payloads, [19.60, 56.90, 93.62, 148.60, 192.87]):   # Table 5.7
        a = acc[pl == m]
        rows.append((f'Table 5.7 ({seeds} seeds): {m * 1e3:.2f} g, mean estimate (g) '
                     f'[{np.mean(np.isfinite(a)) * 100:.1f} % of the runs accepted]', thesis_g,
                     round(float(np.nanmean(a)) * 1e3, 2)))
    setup = ('Setups (not those of the thesis in every respect): open-loop ramp of 1 rad/s '
             'under the motor PD (a = 0.02 s), no strain noise; the estimator with its '
             'low-pass filter on (wf = 10 rad/s; the thesis runs Tables 5.1-5.4 without it); '
             'Table 5.1 with '
             'the printed acceptance rule (window 40, sigma_m = 1 g), Tables 5.2 and 5.4 with '
             'the relative rule (window 100, std < 15 % of the mean) and the beam correction '
             'm = m_e - m_b/4 (m_b assumed, THESIS-NOTES); Table 5.7: closed loop, a step '
             'of 1 rad, strain noise of variance 1e-5, the relative rule.\n\n')
    return '# Chapter 5\n\n' + setup + _table(rows)


def chapter6(out: Path) -> str:
    """Wave schemes on the nonlinear glass-fibre arm (Figs. 6.10, 6.15)."""
    from flexarm_core.scenario import scenario_from_dict
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    rows = []
    for ax, (name, ctrl) in zip(axes, (('wave-absorb (X1 = tip position)',
                                        {'mode': 'absorb', 'x1': 'tip_sensor'}),
                                       ('force waves', {'mode': 'force'}))):
        for slope in (0.1, 0.5, 2.5, None):
            ref = dict(type='step', target=1.0) if slope is None else \
                dict(type='ramp', target=1.0, slope=slope)
            sc = scenario_from_dict(dict(
                platform='glass_fibre', km='thesis', payload=0.04376,
                model={'type': 'nonlinear', 'damping_mode': 'relative', 'substeps': 2},
                sample_time=0.002, duration=25.0, reference=ref, sensors={'encoder': False},
                controller=dict(ctrl, type='wave', a=0.02, compensate_coupling=True)))
            res, m = sc.run()
            lab = 'step' if slope is None else f'p = {slope}'
            ax.plot(res.t, res.theta_t[0], label=lab)
            thesis = ('~0.012' if slope is None else '< 1e-3') if 'absorb' in name else '0'
            rows.append((f'{name}, {lab}: steady-state error (rad)', thesis,
                         float(m['steady_state_error'][0])))
        ax.set_title(name)
        ax.set_ylabel('tip (rad)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel('time (s)')
    fig.tight_layout()
    fig.savefig(out / 'ch6_nonlinear.png', dpi=100)
    plt.close(fig)
    return '# Chapter 6\n\n' + _table(rows) + '\n![waves](ch6_nonlinear.png)\n'


def run(args: argparse.Namespace) -> int:
    """Write the chapters asked for."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chapters = {3: chapter3, 4: chapter4, 5: lambda o: chapter5(o, args.seeds), 6: chapter6}
    wanted = [args.chapter] if args.chapter else sorted(chapters)
    for c in wanted:
        print(f'chapter {c} ...', flush=True)
        text = chapters[c](out)
        (out / f'chapter{c}.md').write_text(text)
        print(f'  wrote {out / f"chapter{c}.md"}', flush=True)
    return 0


def register(sub: Any) -> None:
    """Add ``reproduce`` to the ``flexarm`` parser."""
    p = sub.add_parser('reproduce', help="regenerate the thesis' tables and figures")
    p.add_argument('--chapter', type=int, choices=(3, 4, 5, 6))
    p.add_argument('--out', default='docs/results')
    p.add_argument('--seeds', type=int, default=200, help='noise seeds per payload (Table 5.7)')
    p.set_defaults(func=run)
