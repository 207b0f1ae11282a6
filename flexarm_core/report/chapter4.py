"""Chapter 4 page: the robust controller (Tables 4.1-4.2, Figs. 4.x, two masses)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flexarm_core.plotting import pyplot, save_figure
from flexarm_core.report.page import extras, finish_tip_axes, Row, table, unless


TABLE_4_1 = {'zeros_m': 21.9398, 'pair': complex(-5.1568e-3, 21.9681), 'motor': -3.9951,
             'step': 4.5393}
TABLE_4_2 = {'first': 21.8299, 'second': 415.308}


def _residue_at_zero(model: Any, out: int) -> float:
    """lim s->0 of s Y(s)/V(s): the constant term of the impulse response (model units)."""
    s = 1e-7
    g = model.c[out] @ np.linalg.solve(s * np.eye(model.n_states) - model.a, model.b[:, 0])
    return float((s * g).real)


def _printed_two_masses(c: float, ell: float, m1: float, m: float) -> dict[str, float]:
    """theta_t/theta_m of the printed (4.39a) with gamma = 32 c / (7 l^2) (p. 104).

    gamma (-m1/4 s^2 + 7/4 gamma) / (m1 m s^4 + (m1 + 8 m) gamma s^2 + 7/4 gamma^2): its two
    pole pairs +-j w (rad/s), its real zeros +-sqrt(7 gamma / m1), and the amplitude of
    sin(w t) each pair puts in the impulse response (-2 Im of the residue at +j w).
    """
    from scipy.signal import residue
    gam = 32.0 * c / (7.0 * ell ** 2)
    num = [-gam * m1 / 4, 0.0, 7 / 4 * gam ** 2]
    den = [m1 * m, 0.0, (m1 + 8 * m) * gam, 0.0, 7 / 4 * gam ** 2]
    r, poles, _k = residue(num, den)
    up = sorted((float(pl.imag), -2.0 * float(ri.imag)) for ri, pl in zip(r, poles)
                if pl.imag > 0)
    return {'first': up[0][0], 'second': up[1][0], 'zero': float(np.sqrt(7 * gam / m1)),
            'amp_first': up[0][1], 'amp_second': up[1][1]}


def _m1_for_ratio(c: float, ell: float, m: float) -> float:
    """The m1 (kg) at which (4.39a)'s omega_2/omega_1 is Table 4.2's 415.308/21.8299."""
    from scipy.optimize import brentq

    def gap(m1: float) -> float:
        d = _printed_two_masses(c, ell, m1, m)
        return d['second'] / d['first'] - TABLE_4_2['second'] / TABLE_4_2['first']
    return float(brentq(gap, 0.2, 0.5, xtol=1e-6))


def chapter4(out: Path) -> str:
    """Tables 4.1-4.2, (4.38), section 4.6 and Figs. 4.7-4.9 (robust vs PD vs PID)."""
    from dataclasses import replace

    from flexarm_core.control.motor import gains_from_a
    from flexarm_core.control.pid import (max_real, pd_characteristic, pid_characteristic,
                                          printed_characteristic, tune_closest)
    from flexarm_core.control.robust import (closed_loop_poles, dominant_poles,
                                             motor_time_constants)
    from flexarm_core.models.lumped import clamped_frequencies, single_mass_model, two_mass_model
    from flexarm_core.platforms import load_platform
    from flexarm_core.trajectory import (ArmLimits, delta_min, material_limit, peak_voltage,
                                         PolynomialTrajectory)
    p = load_platform('duraluminium_ch4')
    act = p.actuator
    a, m_nom = 0.0278, 3.0
    c = p.link.stiffness
    ml2 = m_nom * p.link.length ** 2
    rows: list[Row] = []
    more: list[tuple[str, Any]] = []

    # --- Table 4.1: the single-mass model at the nominal 3 kg (p. 95) ---------------------
    sm = single_mass_model(p, m_nom)
    eig = np.linalg.eigvals(sm.a)
    pair = eig[np.argmax(eig.imag)]
    motor = float(np.min(eig.real[np.abs(eig.imag) < 1e-9]))
    w0 = p.omega0(m_nom)
    # Evidence from the printed numbers alone (Vieta): the open loop of theta_t/V is
    # s (s^3 + A s^2 + B s + C) with A = nu/J, B = w0^2 (1 + m l^2/J), C = A w0^2.
    pr, pm, wz = TABLE_4_1['pair'], TABLE_4_1['motor'], TABLE_4_1['zeros_m']
    big_b = pm * 2 * pr.real + abs(pr) ** 2
    coupling = big_b / wz ** 2 - 1                      # m l^2 / J_link implied by the table
    j_needed = (c / wz ** 2) / coupling
    t41 = ('Table 4.1, p. 95')
    rows += [
        Row('natural frequency at 1 kg (Hz)', 'p. 95', 5.96, p.omega0(1.0) / (2 * np.pi), 5e-3,
            note='c of the platform is fitted to this row and the next (../platforms.md)',
            kind='fit'),
        Row('natural frequency at 5 kg (Hz)', 'p. 95', 2.66, p.omega0(5.0) / (2 * np.pi), 5e-3,
            note='c is fitted to this row and the previous', kind='fit'),
        Row('θt/θm pole pair, zeros of θm/V at 3 kg (rad/s)', t41, wz, w0, 5e-3,
            note=f'c = {c:.0f} N m/rad is fitted to the two frequencies above; the printed '
                 f'{wz} at 3 kg needs c = {wz ** 2 * ml2:.0f} (or 2.91 kg)'),
        Row('θt/V lightly damped pair at 3 kg (imaginary part, rad/s)', t41, pr.imag,
            float(pair.imag), 5e-3, status='not reproducible',
            note=f'by Vieta the printed poles and zeros need m l²/J = {coupling:.3g} (a '
                 f'link-side motor inertia J = {j_needed:.0f} kg m²); Kpm = 0.9158, Kvm = '
                 f'0.0481 at a = 0.0278 (p. 95) need Jm nr² = {act.j_link:.3g} kg m², Table '
                 '2.3 gives 137.5: with either the pair sits well above ω0 (flexarm: the '
                 'first)'),
        Row('θt/V real motor pole at 3 kg (1/s)', t41, pm, motor, 5e-3,
            status='not reproducible', note='the same decoupled motor as the row above'),
        Row('θt/V impulse response, constant term (rad/(V s))', t41, TABLE_4_1['step'],
            _residue_at_zero(sm, 1), 5e-3, status='not reproducible',
            note=f'Km/(nr ν): the printed value with the printed motor pole needs ν/Km = '
                 f'{1 / (act.nr * TABLE_4_1["step"]):.3g} N m s/V; Kvm = 0.0481 = 2 a Kpm - '
                 f'ν/Km (3.4) needs {2 * a * 0.9158 - 0.0481:.3g}: the table and the '
                 'inner-loop gains come from different motor constants'),
        Row('θt/V lightly damped pair at 3 kg (real part, 1/s)', t41, pr.real,
            float(pair.real), 5e-3, status='not reproducible',
            note='the pair of the rows above (the decoupled motor)'),
    ]
    # the rest of Table 4.1: the impulse-response terms of each pole (exp·cos, exp·sin at
    # the pair, exp·step at the motor pole); flexarm's model's beside them
    from scipy.signal import residue, ss2tf
    for out_i, name, printed in ((1, 'θt/V', (-0.14496, -0.79919, -4.3943)),
                                 (0, 'θm/V', (7.5038e-4, 1.9948e-3, -4.5400))):
        num, den = ss2tf(sm.a, sm.b[:, :1], sm.c[out_i:out_i + 1], np.zeros((1, 1)))
        res, poles, _k = residue(np.trim_zeros(np.round(num[0], 12), 'f'), den)
        at_pair = res[np.argmax(poles.imag)]
        at_motor = res[np.argmin(np.where(np.abs(poles.imag) < 1e-9, poles.real, 0.0))]
        terms = (2 * float(at_pair.real), -2 * float(at_pair.imag), float(at_motor.real))
        for label, v, ours_v in zip(('exp·cos amplitude at the pair', 'exp·sin amplitude at '
                                     'the pair', 'exp·step amplitude at the motor pole'),
                                    printed, terms):
            rows.append(Row(f'{name} impulse response at 3 kg: {label}', t41, v, ours_v, 5e-3,
                            status='not reproducible',
                            note='the term of a pole the printed inputs cannot give (the '
                                 "pair and motor pole rows above): flexarm's model's term"))
    # --- Table 4.2: two lumped masses, m1 = 0.3 kg (p. 104-105) ----------------------------
    # the thesis' own model: (4.39a) as printed, m1 = 0.3 kg ("the mass of the aluminium
    # bar", p. 104), with the platform's c and with the c Table 4.1's 21.9398 rad/s at 3 kg
    # implies; then flexarm's split (section 2.4.3: m_b/2 at l/2, m_p + m_b/4 at l) for the
    # same m1 = 0.3 kg at mid-span (m_b = 0.6 kg)
    t42 = 'Table 4.2, p. 105'
    ell = p.link.length
    c41 = wz ** 2 * ml2
    ours = _printed_two_masses(c, ell, 0.3, m_nom)
    at41 = _printed_two_masses(c41, ell, 0.3, m_nom)
    with41 = f"(4.39a) with Table 4.1's c = {c41:.0f} N m/rad"
    rows += [
        Row('two masses, (4.39a) with m1 = 0.3 kg: θt/θm first pole pair (rad/s)', t42,
            TABLE_4_2['first'], ours['first'], 5e-3,
            note=f"with the platform's c = {c:.0f} (fitted to 5.96/2.66 Hz); {with41} "
                 f"gives {at41['first']:.4f}: the table's stiffness is Table 4.1's"),
        Row(f'two masses, {with41}: θt/θm first pole pair (rad/s)', t42, TABLE_4_2['first'],
            at41['first'], 5e-4),
        Row(f'two masses, {with41}: amplitude of sin(ω1 t) in θt/θm', t42, 21.9602,
            at41['amp_first'], 5e-4),
        Row(f'two masses, {with41}: θt/θm second pole pair (rad/s)', t42, TABLE_4_2['second'],
            at41['second'], 5e-3,
            note=f"the platform's c gives {ours['second']:.2f}: no one c gives both pairs "
                 '(ω2/ω1 does not depend on c: printed 19.025, (4.39a) '
                 f"{at41['second'] / at41['first']:.3f} at m1 = 0.3 kg; it needs m1 = "
                 f'{_m1_for_ratio(c, ell, m_nom):.3f} kg); cause not found (tried: m1 = 0.15 '
                 'and 0.6 kg, 585 and 295 rad/s; both stiffnesses)'),
        Row(f'two masses, {with41}: amplitude of sin(ω2 t) in θt/θm', t42, -2.4789,
            at41['amp_second'], 5e-3, note='the second pair as the row above'),
        Row(f'two masses, {with41}: real zeros of θt/θm (rad/s)', t42, 386.539,
            at41['zero'], 5e-3,
            note=f"sqrt(7 γ / m1); the platform's c gives {ours['zero']:.2f}, as the second "
                 'pair'),
        Row('two masses, (4.39a): first mode against the single-mass one (relative)',
            'p. 104', '< 0.5 %', ours['first'] / w0 - 1, below=5e-3),
    ]
    p03 = replace(p, link=replace(p.link, mass=0.6))
    tm = two_mass_model(p03, m_nom)
    fr = clamped_frequencies(tm)
    tip_mass = tm.info['masses'][-1]
    split = (f"flexarm's split puts m_p + m_b/4 = {tip_mass:g} kg at the tip (the thesis' "
             '(4.39a) has no m_b/4 there: the rows above), which lowers the first mode')
    rows += [
        Row("two masses, flexarm's split (m_b = 0.6 kg): θt/θm first pole pair (rad/s)", t42,
            TABLE_4_2['first'], float(fr[0]), 5e-3, note=f'c as in Table 4.1, and {split}'),
        Row("two masses, flexarm's split: θt/θm second pole pair (rad/s)", t42,
            TABLE_4_2['second'], float(fr[1]), 5e-3),
        Row("two masses, flexarm's split: first mode against the single-mass one (relative)",
            'p. 104', '< 0.5 %', float(fr[0] / w0 - 1), below=5e-3, note=split),
    ]
    # --- (4.38): the motor pole spread for nu from 0 to 2 nu0 (p. 101) -----------------------
    g = gains_from_a(act.jm, act.nu, act.km, a)
    z0 = motor_time_constants(act.jm, 0.0, act.km, g.kpm, g.kvm)[0]
    spread = motor_time_constants(act.jm, 2 * act.nu, act.km, g.kpm, g.kvm)
    a1, a2 = (float(np.real(v)) for v in spread)
    exact = 5e-3
    rows += [
        Row('Kpm at a = 0.0278 s', 'p. 95', 0.9158, g.kpm, exact,
            note='Jm, ν of the platform are derived from this row and the next', kind='fit'),
        Row('Kvm at a = 0.0278 s (s)', 'p. 95', 0.0481, g.kvm, exact,
            note='(Jm, ν of the platform are derived from these two: a consistency check)',
            kind='fit'),
        Row('ν = 0: motor time constants, real part (s)', '(4.38a), p. 101', 0.02627,
            float(z0.real), exact),
        Row('ν = 0: motor time constants, imaginary part (s)', '(4.38a), p. 101', 0.00916,
            abs(float(z0.imag)), exact),
        Row('ν = 2 ν0: smaller motor time constant (s)', '(4.38b), p. 101', 0.01996,
            min(a1, a2), exact),
        Row('ν = 2 ν0: larger motor time constant (s)', '(4.38b), p. 101', 0.03880,
            max(a1, a2), exact),
        Row('lower bound on β from (4.26) over the spread (s)', 'p. 101', 0.0294,
            (a1 + a2) / 2, exact),
        Row('upper bound on μ from (4.29) and (4.31)', 'p. 101', 1.0,
            min(a1 * a2, abs(z0) ** 2) / a ** 2, exact),
    ]
    # --- section 4.6: the trajectory (p. 96) ------------------------------------------------
    lim5 = material_limit(p, 5.0)
    rows += [
        Row('material limit (3.25) at 5 kg (rad/s²)', 'p. 96', 21.0, lim5, 0.025,
            note=f'(3.25) σe Iz/(m l² yM) with the effective Iz = {p.link.iz:.4g} m⁴ that '
                 f'gives c = {c:.0f} and yM = {p.link.diameter / 2 * 1e3:.2f} mm; the printed '
                 f'21 needs Iz/yM = {21.0 * 5.0 * p.link.length ** 2 / p.link.yield_strength:.3g}'
                 f' m³ (flexarm {p.link.iz / (p.link.diameter / 2):.3g})'),
        Row('peak acceleration with the safety coefficient 0.6 (rad/s²)', 'p. 96', 12.6,
            0.6 * lim5, 0.025, note='0.6 times the row above'),
    ]
    alpha = 12.6                                            # as printed
    dlt = 1.2 * delta_min(alpha, np.pi, 1.5)[0]
    traj = PolynomialTrajectory(alpha, dlt, np.pi, 1.5)
    vpk = max(peak_voltage(traj, ArmLimits.for_platform(p, m, vt=act.v_max))
              for m in (1.0, 5.0))
    rows.append(Row('peak command along the π rad / 1.5 s trajectory, 1-5 kg (V)',
                    'p. 95 (VM = 6 V)', '< 6', vpk, below=6.0))
    more.append(('trajectory of section 4.6 (the thesis gives alphaM = 12.6 rad/s² but no '
                 'deltaM)', f'alphaM = {alpha}, deltaM = 1.2 x the smallest admissible = '
                 f'{dlt:.1f} rad/s⁴'))
    # --- dominant poles and the baselines (p. 98-99) --------------------------------------
    target = dominant_poles(closed_loop_poles(a, a, 0.029, 0.89, a, w0, 1.0, 1e-4))[0]
    printed_target = complex(-13.88, 38.09)

    def pole_text(z: complex) -> str:
        return f'{z.real:.2f} ± {abs(z.imag):.2f}j'

    def dominant(poly: np.ndarray) -> complex:
        r = np.roots(poly)
        cx = r[r.imag > 1e-6]
        return complex(cx[np.argmax(cx.real)])

    alt = {}
    for mu, dl in ((0.85, 1e-4), (0.99, 0.0)):
        dom = dominant_poles(closed_loop_poles(a, a, 0.029, mu, a, w0, 1.0, dl))
        alt[mu] = ', '.join(f'{z.real:.2f}{z.imag:+.2f}j' for z in dom)
    lit_pd = dominant(printed_characteristic(0.85, -0.025, 0.0, a, w0))
    roots_pd = np.roots(printed_characteristic(0.85, -0.025, 0.0, a, w0))
    other_pd = complex(roots_pd[np.argmin(roots_pd.real)])
    lit_pid = dominant(printed_characteristic(1.033, -0.004, 31.022, a, w0))
    dist = abs(lit_pid - printed_target) / abs(printed_target)
    rows += [
        Row('robust scheme: dominant poles at 3 kg (β = 0.029, μ = 0.89, δ = 1e-4)', 'p. 98',
            pole_text(printed_target), pole_text(target), status='not reproducible',
            note='the closed loop (4.17) of the printed Re and H: μ = 0.85 gives '
                 f'{alt[0.85]}, μ = 0.99 with δ = 0 {alt[0.99]} (with '
                 'δ = 1e-4 unstable); the printed pair is where the printed PID (4.37) with '
                 'its printed gains puts its own (next rows)'),
        Row('PID (4.37) as printed, printed gains: dominant pair at 3 kg', 'p. 98-99',
            pole_text(printed_target), pole_text(lit_pid),
            status='reproduced' if dist < 0.02 else 'differs',
            note=f'{dist * 100:.1f} % from the printed target (tolerance 2 %: the pair moves '
                 f'{abs(wz - w0) / wz * 100:.1f} % with ω0, see Table 4.1)'),
        Row('PD (4.36) as printed, printed gains: dominant pair at 3 kg', 'p. 98',
            f'as close as possible to {pole_text(printed_target)}', pole_text(lit_pd),
            status='differs',
            note='two gains cannot place the pair; the printed gains put the dominant pair '
                 f'here and the other at {pole_text(other_pd)}'),
    ]
    kp, kv = tune_closest('pd', a, w0, target)
    kpi = tune_closest('pid', a, w0, target)
    laws = {
        'PD (4.36) as printed, printed gains': lambda w: printed_characteristic(
            0.85, -0.025, 0.0, a, w),
        'PID (4.37) as printed, printed gains': lambda w: printed_characteristic(
            1.033, -0.004, 31.022, a, w),
        'PD on the tip error, printed gains': lambda w: pd_characteristic(0.85, -0.025, a, w),
        'PD on the tip error, re-derived gains': lambda w: pd_characteristic(kp, kv, a, w),
        'PID on the tip error, re-derived gains': lambda w: pid_characteristic(*kpi, a, w),
    }
    claims = {'PD': ('unstable at 1 kg only', lambda st: st == [False] + [True] * 4),
              'PID': ('stable at 1-5 kg', lambda st: all(st))}
    for name, charf in laws.items():
        res = [max_real(charf(p.omega0(m))) for m in (1.0, 2.0, 3.0, 4.0, 5.0)]
        stable = [r < 0 for r in res]
        claim, ok = claims[name.split()[0]]
        text = ', '.join(f'{m} kg {"stable" if s else "unstable"}'
                         for m, s in zip(range(1, 6), stable))
        why = {
            'PD (4.36) as printed, printed gains':
                'the printed law and gains are stable at every payload; at rest θm = Kpe θrt '
                '(DC gain 0.85), so it is not a tip-position loop',
            'PD on the tip error, printed gains':
                'the reconstruction with the printed gains is unstable at every payload: '
                'the printed gains belong to the printed law',
            'PD on the tip error, re-derived gains':
                "gains tuned by the thesis' rule on the reconstruction (Kp = "
                f'{kp:.3f}, Kv = {kv:.3f} s); unstable at 2 kg too',
            'PID on the tip error, re-derived gains':
                f'Kp = {kpi[0]:.3f}, Kv = {kpi[1]:.4f} s, Ki = {kpi[2]:.3f} 1/s by the same '
                'rule; unstable at the light payloads like the PD',
        }.get(name, '')
        rows.append(Row(f'{name}: stability over 1-5 kg [largest real part {max(res):.3g} '
                        '1/s]', 'Figs. 4.8-4.9, p. 98-99', claim, text,
                        status='reproduced' if ok(stable) else 'differs', note=why))
    ctrls = {
        'robust (Fig. 4.7)': {'type': 'robust', 'beta': 0.029, 'mu': 0.89},
        'PD (4.36) as printed (Fig. 4.8)': {'type': 'pid', 'form': 'printed', 'kp': 0.85,
                                            'kv': -0.025, 'tau': 1e-4},
        'PID (4.37) as printed (Fig. 4.9)': {'type': 'pid', 'form': 'printed', 'kp': 1.033,
                                             'kv': -0.004, 'ki': 31.022, 'tau': 1e-4},
        'PD on the tip error, re-derived': {'type': 'pid', 'kp': kp, 'kv': kv, 'tau': 1e-4},
        'PID on the tip error, re-derived': {'type': 'pid', 'kp': kpi[0], 'kv': kpi[1],
                                             'ki': kpi[2], 'tau': 1e-4}}
    plt = pyplot()
    fig, axes = plt.subplots(len(ctrls), 1, figsize=(8, 13), sharex=True)
    for ax, (name, ctrl) in zip(axes, ctrls.items()):
        tips, finals = [], []
        for m in (1.0, 2.0, 3.0, 4.0, 5.0):
            res = _ch4_move(m, ctrl, a, alpha, dlt)
            th = res.theta_t[0]
            ax.plot(res.t, np.clip(th, -1, 5), label=f'{m:g} kg')
            if np.all(np.isfinite(th)) and np.max(np.abs(th)) < 10:
                tips.append(th)
                finals.append(th[-1])
        ax.plot(res.t, res.reference[:, 0], 'k--', lw=1)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel('θt (rad)')
        ax.grid(True, alpha=0.3)
        if len(tips) > 1:
            tips_a = np.array(tips)
            more.append((f'{name}: largest tip spread over the bounded payloads (rad) '
                         f'[{len(tips)} of 5 bounded in 3 s]',
                         float(np.max(tips_a.max(0) - tips_a.min(0)))))
        if finals:
            more.append((f'{name}: tip at 3 s, mean over the bounded payloads (rad)',
                         float(np.mean(finals))))
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    save_figure(fig, out / 'ch4_payloads.png')
    plt.close(fig)
    head = ('# Chapter 4\n\nPlatform `duraluminium_ch4` (c, Jm, ν as chapter 4 implies them, '
            'see ../platforms.md), a = 0.0278 s, 1-5 kg, nominal 3 kg.  Robust: β = 0.029, '
            'μ = 0.89 (the ±10 % stiffness margin of Fig. 4.7 needs μ < 0.9; p. 95 prints '
            'μ = 0.99, which with δ = 1e-4 is unstable here: see ../chapter4.md).  The PD and '
            "PID run twice: as printed with the thesis' gains, and as flexarm's "
            "reconstruction on the tip error with gains re-derived by the thesis' tuning "
            'rule (the printed gains make the reconstruction unstable).\n\n')
    sens_rows, sens_more = _ch4_sensitivity(out, p, a, alpha, dlt)
    two_rows, two_more = _ch4_two_mass(out, a, alpha, dlt)
    fig_rows = _ch4_figures(a, alpha, dlt)
    return (head + table(rows + fig_rows + sens_rows + two_rows)
            + extras(more + sens_more + two_more)
            + '\n![Figs. 4.7-4.9](ch4_payloads.png)\n'
            + '\n![Figs. 4.10-4.13](ch4_sensitivity.png)\n'
            + '\n![Figs. 4.14-4.15](ch4_two_mass.png)\n')


def _ch4_move(m: float, ctrl: dict[str, Any], a: float, alpha: float, dlt: float,
              tf: float = 1.5, compensate: bool = True, duration: float = 3.0) -> Any:
    """Section 4.6's pi rad move on ``duraluminium_ch4`` at ``m`` kg under ``ctrl``.

    Analog inner loop of time constant ``a``, exact hold, no encoder; the polynomial
    (``alpha``, ``dlt``) of the 1.5 s move time-scaled to ``tf`` (alphaM as the time
    squared, deltaM to the fourth), from 0.1 s.  Returns the simulation result.
    """
    from flexarm_core.scenario import scenario_from_dict
    k = 1.5 / tf
    sc = scenario_from_dict(dict(
        platform='duraluminium_ch4', payload=m, model={'type': 'single_mass'},
        sample_time=0.002, duration=duration, hold='exact',
        reference=dict(type='polynomial', target=np.pi, tf=tf, alpha=alpha * k ** 2,
                       delta=dlt * k ** 4, t0=0.1),
        controller=dict(ctrl, a=a, compensate_coupling=compensate, inner_loop='analog'),
        sensors={'encoder': False}))
    with np.errstate(all='ignore'):
        return sc.run()[0]


def _ch4_figures(a: float, alpha: float, dlt: float) -> list[Row]:
    """Figs. 4.5-4.7, 4.9 (simulations) and 4.17 (rig): the claims the text makes of them.

    The loop of Figs. 4.7-4.9 (``duraluminium_ch4``, analog inner loop, exact hold, the
    pi rad / 1.5 s polynomial from 0.1 s, no saturation: the section's simulations go past
    the 6 V budget on purpose, "faster trajectories are not physically feasible").  Fig. 4.5
    runs the nominal move time-scaled to 0.3, 0.5, 1 and 1.5 s (alphaM and deltaM scaled as
    the time squared and to the fourth: the thesis gives neither), 3 kg.  Fig. 4.17 is the
    rig at 0.96, 1.56 and 2.96 kg with beta = 0.031, mu = 0.85, simulated with the standard
    scheme (the rig's split of Re into an offline and a feedback half, Fig. 4.16, is not
    modelled), 4 s.
    """
    from flexarm_core.metrics import settling_time

    def run(m: float, ctrl: dict[str, Any], tf: float = 1.5, comp: bool = True,
            duration: float = 3.0) -> Any:
        return _ch4_move(m, ctrl, a, alpha, dlt, tf, comp, duration)

    robust = {'type': 'robust', 'beta': 0.029, 'mu': 0.89}
    rows = []
    tfs = (0.3, 0.5, 1.0, 1.5)
    peaks = [float(np.max(run(3.0, robust, tf).theta_t[0])) for tf in tfs]
    inside = max(peaks) <= 3.2
    rows.append(Row('Fig. 4.5: robust, largest tip angle for moves of π rad in 0.3 / 0.5 / 1 / '
                    '1.5 s, 3 kg (rad)', 'p. 96, Fig. 4.5',
                    "a good response (the plot's axis tops at 3.2 rad)",
                    ' / '.join(f'{x:.4g}' for x in peaks),
                    status='reproduced' if inside else 'differs',
                    note=unless(inside, ', '.join(
                        f'the {tf:g} s move overshoots {(x / np.pi - 1) * 100:.1f} %'
                        for tf, x in zip(tfs, peaks) if x > 3.2)
                        + ' (above the axis); the thesis gives no alphaM, deltaM for the '
                          'faster moves (here the nominal one time-scaled): cause not '
                          'found')))
    with_c, without = run(3.0, robust), run(3.0, robust, comp=False)
    t = with_c.t
    gap = np.abs(with_c.theta_t[0] - without.theta_t[0])
    inset = float(np.max(gap[(t >= 1.92) & (t <= 2.04)]))
    small = inset < 5e-4
    rows.append(Row('Fig. 4.6: the tip with and without the Γcoup term of the motor loop, '
                    'largest difference over the inset 1.92-2.04 s, 3 kg (rad)',
                    'p. 96-97, Fig. 4.6',
                    'not noticeably affected (the inset spans 3.1415-3.142 rad)', inset,
                    status='reproduced' if small else 'differs',
                    note=unless(small, f'over the whole move it is {np.max(gap):.3g} rad: '
                                'with the motor constants the printed Kpm, Kvm imply (Jm = '
                                '1.60e-4 kg m² motor side, ../platforms.md) the coupling '
                                'torque moves the motor loop more than the thesis saw; its own '
                                'Jm is not printed: cause not found')))
    over, err = [], []
    for m in (1.0, 2.0, 3.0, 4.0, 5.0):
        res = run(m, robust)
        over.append(float(np.max(res.theta_t[0]) / np.pi - 1) * 100)
        err.append(float(np.max(np.abs(res.theta_t[0] - res.reference[:, 0]))))
    ok = max(over) < 1.0
    rows.append(Row('Fig. 4.7: robust, overshoot at 1 / 2 / 3 / 4 / 5 kg (%) [largest tracking '
                    'error, rad]', 'p. 98, Fig. 4.7',
                    'nearly negligible (read: under 1 % of the move), all responses very '
                    'close, excellent tracking',
                    ' / '.join(f'{x:.2g}' for x in over) + f' [{max(err):.2g}]',
                    status='reproduced' if ok else 'differs',
                    note=unless(ok, 'the robust loop overshoots more than 1 %')))
    pid = {'type': 'pid', 'form': 'printed', 'kp': 1.033, 'kv': -0.004, 'ki': 31.022,
           'tau': 1e-4}
    delays = []
    for m in (1.0, 2.0, 3.0, 4.0, 5.0):
        res = run(m, pid)
        tip, ref = res.theta_t[0], res.reference[:, 0]
        bounded = bool(np.all(np.isfinite(tip)) and np.max(np.abs(tip)) < 10)
        delays.append(float(res.t[np.argmax(tip >= np.pi / 2)] - res.t[np.argmax(
            ref >= np.pi / 2)]) if bounded else float('nan'))
    grows = bool(np.all(np.isfinite(delays)) and np.all(np.diff(delays) > 0))
    rows.append(Row('Fig. 4.9: PID (4.37) as printed, delay of the tip behind the reference '
                    'at π/2, 1 / 2 / 3 / 4 / 5 kg (s)', 'p. 99, Fig. 4.9',
                    'a delay that increases as the tip mass grows',
                    ' / '.join(f'{x:.3g}' for x in delays),
                    status='reproduced' if grows else 'differs',
                    note=unless(grows, 'the delay does not grow with every payload step')))
    rig_ctrl = {'type': 'robust', 'beta': 0.031, 'mu': 0.85}
    over, ss, ts = [], [], []
    for m in (0.96, 1.56, 2.96):
        res = run(m, rig_ctrl, duration=4.0)
        tip = res.theta_t[0]
        over.append(float(np.max(tip) / np.pi - 1) * 100)
        ss.append(abs(float(tip[-1]) / np.pi - 1) * 100)
        ts.append(float(settling_time(res.t, tip, np.pi, 0.0)))
    rig = ("a rig measurement; flexarm's value is its model of the same loop (standard scheme, "
           'no friction, no noise)')
    rows += [
        Row('Fig. 4.17 (experiments): β = 0.031, μ = 0.85, settling at 0.96 / 1.56 / 2.96 kg '
            '(s)', 'p. 107, Fig. 4.17', 'the same settling time for the three masses',
            ' / '.join(f'{x:.4g}' for x in ts), note=rig, status='rig', kind='rig'),
        Row('Fig. 4.17 (experiments): overshoot at 0.96 / 1.56 / 2.96 kg (%)',
            'p. 107, Fig. 4.17', 'almost negligible', ' / '.join(f'{x:.2g}' for x in over),
            note=rig, status='rig', kind='rig'),
        Row('Fig. 4.17 (experiments): steady-state error at 4 s, 0.96 / 1.56 / 2.96 kg (% of '
            'the final position)', 'p. 107, Fig. 4.17', '< 0.1',
            ' / '.join('< 1e-6' if x < 1e-6 else f'{x:.2g}' for x in ss), note=rig,
            status='rig', kind='rig')]
    return rows


def _ch4_two_mass(out: Path, a: float, alpha: float, dlt: float
                  ) -> tuple[list[Row], list[tuple[str, Any]]]:
    """Section 4.6.4, Figs. 4.14-4.15: the robust loop on the two lumped masses plant.

    The plant of Table 4.2 (``duraluminium_ch4`` with m1 = 0.3 kg at mid-span, i.e. a
    0.6 kg bar), the analog loops, the pi rad / 1.5 s move of Figs. 4.7-4.9.  The
    single-mass design (4.32) is judged by the closed loop's eigenvalues; the (4.41)-(4.42)
    variant with the printed beta' = 0.06, delta' = 0.0048 (mu = 0.89 as in Figs. 4.7-4.13;
    the section prints no mu) is simulated over 2-5 kg, the payloads of Fig. 4.15.
    """
    import tempfile

    from flexarm_core.control.linear import passthrough
    from flexarm_core.metrics import max_tracking_error
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import scenario_from_dict
    from flexarm_core.simulation import analog_servo
    rows: list[Row] = []
    more: list[tuple[str, Any]] = []
    single = {'type': 'robust', 'beta': 0.029, 'mu': 0.89}
    variant = dict(single, two_mass=True, beta2=0.06, delta2=0.0048)
    move = dict(type='polynomial', target=np.pi, tf=1.5, alpha=alpha, delta=dlt, t0=0.1)
    payloads = (2.0, 3.0, 4.0, 5.0)
    with tempfile.TemporaryDirectory() as tmp:
        path = _platform_variant(Path(tmp), 'duraluminium_ch4', 'bar_0.6kg', 'link', mass=0.6)

        def scen(ctrl: dict[str, Any], m: float, model: str = 'two_mass',
                 platform: str = str(path)) -> Any:
            return scenario_from_dict(dict(
                platform=platform, payload=m, model={'type': model}, sample_time=0.002,
                duration=3.0, hold='exact', reference=move, sensors={'encoder': False},
                controller=dict(ctrl, a=a, compensate_coupling=True, inner_loop='analog')))

        def loop(ctrl: dict[str, Any], m: float) -> tuple[Any, Any, Any]:
            sc = scen(ctrl, m)
            plant = sc.build_plant()
            c = sc.build_controller(plant)
            return plant, c, analog_servo(plant, c.inner.config, c.outer)

        def max_real(ctrl: dict[str, Any], m: float) -> float:
            return float(np.max(loop(ctrl, m)[2].eigenvalues().real))

        def mu_limit(delta: float, m: float) -> float:
            lo, hi = 0.0, 0.999
            for _ in range(30):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if max_real(dict(single, mu=mid, delta=delta), m) < 0 \
                    else (lo, mid)
            return lo
        # the bound mu < 7/16 (p. 104): the high-frequency gain of G_coup/theta_m with both
        # masses held, against the c the single-mass design assumes
        plant = loop(single, 3.0)[0]
        k_hf = float(plant.c[plant.output_names.index('g_coup'),
                             plant.state_names.index('theta_m')])
        c = load_platform(str(path)).link.stiffness
        limits = {m: mu_limit(1e-7, m) for m in payloads}
        worst = min(limits.values())
        rows.append(Row('single-mass design (4.32) on the two-mass plant: largest stable μ, '
                        'δ = 1e-7 s, 2-5 kg', 'p. 104', 7 / 16, worst, 0.01,
                        note=unless(abs(worst / (7 / 16) - 1) <= 0.01,
                                    'the bound moves with δ')))
        more += [('single-mass design on the two-mass plant: c over the high-frequency '
                  'G_coup/θm with both masses held (the δ → 0 limit of the row above)',
                  c / k_hf),
                 ('single-mass design on the two-mass plant with δ = 1e-4 s (the (4.32) '
                  'of Figs. 4.7-4.13): largest stable μ at 3 kg', mu_limit(1e-4, 3.0))]
        # Fig. 4.14: the Nyquist plot of Re' M G_t H C on the two-mass plant
        stable = {m: max_real(variant, m) for m in payloads}
        ok = all(v < 0 for v in stable.values())
        rows.append(Row("(4.41)-(4.42), β' = 0.06, δ' = 0.0048: closed loop on the two-mass "
                        'plant, 2-5 kg [largest real part '
                        f'{max(stable.values()):.3g} 1/s]', 'Fig. 4.14, p. 104-105', 'stable',
                        'stable' if ok else 'unstable', status='reproduced' if ok else
                        'differs', note=unless(ok, 'a closed-loop eigenvalue in the right '
                                               'half plane')))
        # theta_rm -> G_coup through the closed motor loop and the plant, then G_coup ->
        # theta_rm through the controller (k Re'), with the sign of negative feedback
        plant, ctrl, _ = loop(variant, 3.0)
        servo = analog_servo(plant, ctrl.inner.config, passthrough())
        s_jw = 1j * np.logspace(-1, 4, 4000)
        nyq = -(servo.frequency_response(s_jw, 'g_coup', 0)
                * ctrl.outer.frequency_response(s_jw, 1))
        plt = pyplot()
        fig, (ax_n, ax_t) = plt.subplots(2, 1, figsize=(8, 9))
        ax_n.plot(nyq.real, nyq.imag, lw=1, label='ω > 0')
        ax_n.plot(nyq.real, -nyq.imag, 'C0--', lw=0.6, label='ω < 0')
        ax_n.plot([-1], [0], 'r+', ms=10)
        ax_n.set_xlim(-4, 2)
        ax_n.set_ylim(-3, 3)
        ax_n.set_xlabel('Re')
        ax_n.set_ylabel('Im')
        ax_n.set_title("Fig. 4.14: Nyquist of Re' M G H C, two masses, 3 kg (near -1; "
                       f'the resonances reach |L| = {np.max(np.abs(nyq)):.0f})', fontsize=9)
        ax_n.grid(True, alpha=0.3)
        ax_n.legend(fontsize=7)
        # Fig. 4.15: the variant over 2-5 kg, against the single-mass scheme's own plant
        errs, tips = {}, []
        for m in payloads:
            with np.errstate(all='ignore'):
                res = scen(variant, m).run()[0]
            ax_t.plot(res.t, res.theta_t[0], label=f'm = {m:g} kg')
            errs[m] = float(max_tracking_error(res.reference[:, 0], res.theta_t)[0])
            tips.append(res.theta_t[0])
        ax_t.plot(res.t, res.reference[:, 0], 'k--', lw=1, label='reference')
        window = (res.t >= 1.8) & (res.t <= 2.8)
        zoom = ax_t.inset_axes([0.55, 0.12, 0.4, 0.45])
        for th in tips:
            zoom.plot(res.t[window], th[window], lw=1)
        zoom.set_ylim(3.1, 3.2)
        zoom.grid(True, alpha=0.3)
        zoom.tick_params(labelsize=7)
        lo_w = float(min(th[window].min() for th in tips))
        hi_w = float(max(th[window].max() for th in tips))
        inside = lo_w >= 3.1 and hi_w <= 3.2
        rows.append(Row('Fig. 4.15: tip over 1.8-2.8 s with (4.41)-(4.42), 2-5 kg (rad)',
                        'Fig. 4.15, p. 106', 'inside its inset, 3.1-3.2',
                        f'{lo_w:.4f} to {hi_w:.4f}',
                        status='reproduced' if inside else 'differs',
                        note=unless(inside, 'the tip leaves the inset')))
        singles = [scen(single, m, 'single_mass', 'duraluminium_ch4').run()[0] for m in payloads]
        dev_two = max(float(np.max(np.abs(th[window] - np.pi))) for th in tips)
        dev_one = max(float(np.max(np.abs(r_.theta_t[0][window] - np.pi))) for r_ in singles)
        base = max(float(max_tracking_error(r_.reference[:, 0], r_.theta_t)[0])
                   for r_ in singles)
        worse = dev_two / dev_one
        slight = 1.0 < worse < 3.0
        rows.append(Row('Fig. 4.15: largest deviation from π over 1.8-2.8 s (the insets), '
                        'two-mass scheme on the two-mass plant over the single-mass scheme on '
                        'its plant (Fig. 4.7), 2-5 kg', 'p. 106',
                        'slightly worse (read: 1-3 times)', worse,
                        status='reproduced' if slight else 'differs',
                        note=unless(slight, f'{dev_two:.3g} rad against {dev_one:.3g} rad: '
                                    + ('better' if worse <= 1 else 'the overshoot of the '
                                        "lead β' = 0.06 s ≈ 2.2 a the thesis describes; "
                                        'both stay inside insets 0.1 rad tall, which is '
                                        'what the printed figures let one compare'))))
        more.append(('Fig. 4.15: largest tracking error over the move, two-mass scheme over '
                     'the single-mass scheme on its plant, 2-5 kg',
                     max(errs.values()) / base))
        more.append(('Fig. 4.15: largest tracking error per payload, 2 / 3 / 4 / 5 kg (rad)',
                     ', '.join(f'{errs[m]:.4g}' for m in payloads)))
    ax_t.set_xlabel('t (s)')
    ax_t.set_ylabel('θt (rad)')
    ax_t.set_title('Fig. 4.15: (4.41)-(4.42), two masses, 2-5 kg', fontsize=9)
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / 'ch4_two_mass.png')
    plt.close(fig)
    return rows, more


def _ch4_sensitivity(out: Path, p: Any, a: float, alpha: float, dlt: float
                     ) -> tuple[list[Row], list[tuple[str, Any]]]:
    """Figs. 4.10-4.13: the robust loop under an initial deflection, errors in c and nu, noise.

    The analog loops of section 4.6 on ``duraluminium_ch4``, the pi rad / 1.5 s move at
    3 kg, beta = 0.03 (the thesis' choice in section 4.6.2, above the (4.38) bound 0.0294)
    and mu = 0.89 (the printed 0.99 is unstable here; with beta = 0.029 and mu = 0.89,
    c_e = 0.9 c diverges: that pair sits on the margin's edge).
    """
    import tempfile

    from flexarm_core.control.motor import gains_from_a
    from flexarm_core.metrics import settling_time
    from flexarm_core.scenario import scenario_from_dict
    rows: list[Row] = []
    more: list[tuple[str, Any]] = []
    robust = {'type': 'robust', 'beta': 0.03, 'mu': 0.89, 'compensate_coupling': True,
              'inner_loop': 'analog'}
    move = dict(type='polynomial', target=np.pi, tf=1.5, alpha=alpha, delta=dlt, t0=0.1)

    def run(platform: str = 'duraluminium_ch4', payload: float = 3.0, ctrl: Any = None,
            **extra: Any) -> Any:
        sc = scenario_from_dict(dict(platform=platform, payload=payload,
                                     model={'type': 'single_mass'}, sample_time=0.002,
                                     duration=3.0, reference=extra.pop('reference', move),
                                     controller=ctrl or dict(robust, a=a),
                                     sensors={'encoder': False},
                                     hold=extra.pop('hold', 'exact'), **extra))
        with np.errstate(all='ignore'):
            return sc.run()[0]
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(8, 11), sharex=True)
    # Fig. 4.10: released from a tip deflection of 5 degrees, 1-5 kg, reference at rest
    settle = []
    for m in (1.0, 2.0, 3.0, 4.0, 5.0):
        res = run(payload=m, reference={'type': 'step', 'target': 0.0},
                  initial={'deflection': 0.0872}, hold='zoh')
        axes[0].plot(res.t, res.theta_t[0], label=f'{m:g} kg')
        ts = settling_time(res.t, res.theta_t, 0.0, 0.0872)[0]
        settle.append(float(ts))
    slower = all(b >= a_ for a_, b in zip(settle, settle[1:]))
    rows.append(Row('Fig. 4.10: settling (2 % of 0.0872 rad) from a 5° tip deflection, 1 / 2 / '
                    '3 / 4 / 5 kg (s)', 'Fig. 4.10, p. 100',
                    'slower as the tip mass increases', ', '.join(f'{x:.3g}' for x in settle),
                    status='reproduced' if slower else 'differs',
                    note='' if slower else f'slower from 2 kg up, but 1 kg ({settle[0]:.3g} '
                    f's) settles after 2 kg ({settle[1]:.3g} s): the vibration pair is least '
                    'damped at the lightest payload'))
    axes[0].set_title('Fig. 4.10: initial deflection 0.0872 rad', fontsize=9)
    # Fig. 4.11: c_e = 0.9-1.1 c at the nominal payload
    base = run(ctrl=dict(robust, a=a))
    spreads = []
    for err in (-0.1, -0.05, 0.0, 0.05, 0.1):
        res = base if err == 0.0 else run(ctrl=dict(robust, a=a, c_error=err))
        axes[1].plot(res.t, res.theta_t[0], label=f'c_e = {1 + err:g} c')
        spreads.append(float(np.max(np.abs(res.theta_t[0] - base.theta_t[0]))))
    rows.append(Row('Fig. 4.11: largest tip deviation from c_e = c over c_e = 0.9-1.1 c, 3 kg '
                    '(rad)', 'Fig. 4.11, p. 101',
                    'practically imperceptible (its inset spans 0.012 rad)', max(spreads),
                    below=0.012, note=unless(max(spreads) < 0.012,
                                             'the deviations exceed the inset')))
    axes[1].set_title('Fig. 4.11: stiffness estimation error', fontsize=9)
    # Fig. 4.12: the plant's nu from 0 to 2 nu0, the controller designed for nu0
    g = gains_from_a(p.actuator.jm, p.actuator.nu, p.actuator.km, a)
    fixed = dict(robust, kpm=g.kpm, kvm=g.kvm)
    dev = []
    with tempfile.TemporaryDirectory() as tmp:
        ref_run = None
        for scale in (0.0, 0.5, 1.0, 1.5, 2.0):
            path = _platform_variant(Path(tmp), 'duraluminium_ch4', f'nu{scale:g}', 'actuator',
                                     nu=p.actuator.nu * scale)
            res = run(platform=str(path), ctrl=fixed)
            ref_run = res if scale == 1.0 else ref_run
            axes[2].plot(res.t, res.theta_t[0], label=f'ν = {scale:g} ν0')
            dev.append(res.theta_t[0])
    dev_max = float(max(np.max(np.abs(d - ref_run.theta_t[0])) for d in dev))
    rows.append(Row('Fig. 4.12: largest tip deviation from ν = ν0 over ν = 0-2 ν0, 3 kg (rad)',
                    'Fig. 4.12, p. 102', 'very small variations (its inset spans 0.002 rad)',
                    dev_max, below=0.002, note=unless(
                        dev_max < 0.002, 'with μ = 0.89 (the printed μ = 0.99 is unstable '
                        'here, see the head) the friction moves the tip more than the inset '
                        'shows')))
    axes[2].set_title('Fig. 4.12: viscous friction 0-2 ν0 (controller for ν0)', fontsize=9)
    # Fig. 4.13: white noise of 0.4476 N m on the coupling torque
    quiet = run(hold='zoh')
    noisy = run(hold='zoh', noise={'strain_std': 0.4476, 'seed': 1})
    axes[3].plot(quiet.t, quiet.theta_t[0], label='no noise')
    axes[3].plot(noisy.t, noisy.theta_t[0], label='σ = 0.4476 N m')
    noise_dev = float(np.max(np.abs(noisy.theta_t[0] - quiet.theta_t[0])))
    rows.append(Row('Fig. 4.13: largest tip deviation caused by gauge noise σ = 0.4476 N m, '
                    '3 kg (rad)', 'Fig. 4.13, p. 103', 'a small effect (its inset spans '
                    '0.012 rad)', noise_dev, below=0.012,
                    note=unless(noise_dev < 0.012, 'the noise moves the tip more than the '
                                'inset shows')))
    more.append(('Fig. 4.13: command noise, RMS of V above 20 Hz with σ = 0.4476 N m, the '
                 'analog loop unsaturated (V; the lead terms 1/β, 1/δ with δ = 1e-4 s amplify '
                 'the noise far beyond the motor range)',
                 float(_hf_rms(noisy.t, noisy.command[0]))))
    axes[3].set_title('Fig. 4.13: strain-gauge noise', fontsize=9)
    finish_tip_axes(fig, axes, out / 'ch4_sensitivity.png', 7)
    return rows, more


def _platform_variant(tmp: Path, base: str, suffix: str, section: str,
                      **values: float) -> str:
    """A platform file in ``tmp``: ``base`` with ``section``'s ``values`` replaced."""
    import yaml

    from flexarm_core.paths import config_dir
    from flexarm_core.platforms import load_yaml
    data = load_yaml(config_dir() / 'platforms' / f'{base}.yaml')
    variant = dict(data, name=f'{base}_{suffix}')
    variant[section] = dict(data[section], **values)
    path = tmp / f'{base}_{suffix}.yaml'
    path.write_text(yaml.safe_dump(variant))
    return str(path)


def _hf_rms(t: Any, v: Any) -> float:
    from flexarm_core.study.peers import command_noise
    return float(command_noise(t, v)[0])
