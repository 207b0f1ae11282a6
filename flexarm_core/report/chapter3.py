"""Chapter 3 page: gains (3.4)/(3.14), the feasibility region (Fig. 3.7), the rules."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from flexarm_core.plotting import pyplot, save_figure
from flexarm_core.report.page import extras, finish_tip_axes, Row, small_value, table, unless


def chapter3(out: Path) -> str:
    """Gains (3.4)/(3.14), feasibility region (Fig. 3.7), selection rules, inversion."""
    from flexarm_core.control.motor import gains_from_a, gains_from_budget
    from flexarm_core.platforms import load_platform
    from flexarm_core.plotting import plot_region, plot_trajectory
    from flexarm_core.scenario import load_scenario
    from flexarm_core.trajectory import (ArmLimits, design, feasibility, material_limit,
                                         PolynomialTrajectory, region)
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
    seven = feasibility(7.0, 1.0, 1.0, lim)
    inside = seven.delta_min < 1400.0 < seven.delta_max
    shown = {'min-accel': 'Fig. 3.8', 'max-accel': 'Fig. 3.9', 'min-snap': 'Fig. 3.10',
             'centre': 'Fig. 3.11'}
    for rule, fig_no in shown.items():
        d = design(1.0, 1.0, lim, rule)
        plot_trajectory(PolynomialTrajectory(d.alpha, d.delta, 1.0, 1.0), lim,
                        str(out / f'ch3_trajectory_{rule}.png'),
                        f'{fig_no}: {rule} ({d.alpha:.3f}, {d.delta:.1f})')
    plot_trajectory(PolynomialTrajectory(9.0, 1600.0, 1.0, 1.0), lim,
                    str(out / 'ch3_trajectory_selected.png'),
                    'Fig. 3.12: the selected (9, 1600)')
    ml = material_limit(p, 0.06082)
    exact = 5e-3       # closed forms: the printed 3-4 digits are the only error
    rows = [Row('Kpm (Vp = 0.8 V, dθ = 0.2 rad)', '(3.14), p. 65', 3.86, g.kpm, exact),
            Row('Kvm (s)', '(3.14), p. 65', 0.0639, g.kvm, exact),
            Row('a (s)', '(3.3), p. 65', 0.00888, g.a, exact),
            Row('Kpm at a = 0.02 s', '(3.4), p. 126', 0.760, g2.kpm, exact),
            Row('Kvm at a = 0.02 s (s)', '(3.4), p. 126', 0.0258, g2.kvm, exact),
            Row('deltaM min at alphaM = 9 (rad/s⁴)', 'p. 70', 1296.0, row.delta_min, exact),
            Row('deltaM max at alphaM = 9 (rad/s⁴)', 'p. 70', 1899.0, row.delta_max, exact),
            Row('max-acceleration corner alphaM (rad/s²)', 'p. 67', 9.69, hi[0], exact),
            Row('max-acceleration corner deltaM (rad/s⁴)', 'p. 67', 1829.0, hi[1], exact),
            Row('min-acceleration corner alphaM (rad/s²)', 'p. 67', 4.88, lo[0], exact),
            Row('min-acceleration corner deltaM (rad/s⁴)', 'p. 67', 2401.2, lo[1], exact),
            Row('lowest snap (three bounds meet) alphaM (rad/s²)', 'p. 67, Fig. 3.10', 8.0,
                snap.alpha, exact),
            Row('lowest snap deltaM (rad/s⁴)', 'p. 67, Fig. 3.10', 512.0, snap.delta, exact),
            Row('example point far from every limit (7, 1400)', 'p. 67, Fig. 3.11',
                'inside', f'{"inside" if inside else "outside"}: deltaM in '
                f'({seven.delta_min:.0f}, {seven.delta_max:.0f}) at alphaM = 7',
                status='reproduced' if inside else 'differs',
                note='' if inside else 'the printed example lies outside the region'),
            Row('material limit at 60.82 g (rad/s²)', '(3.26), p. 65', 21.65, ml, exact,
                status='not reproducible',
                note=f'(3.26) with Δθ = 0.2 rad, c = {p.link.stiffness:.4g} N m/rad, '
                     f'l = {p.link.length:g} m gives {ml:.4g}; the printed value is '
                     f'{21.65 / ml:.3f} times that, and no printed input gives it'),
            Row('minimum-energy rule, tip reading of (3.31): alphaM (rad/s²)', '(3.31), p. 70',
                9.69, tip.alpha, exact,
                note='interpretation: the energy of the tip trajectory; see the next row'),
            Row('minimum-energy rule, (3.31) as printed (motor energy): alphaM (rad/s²)',
                '(3.31), p. 70', 9.69, mot.alpha, exact,
                note=f'the printed reading selects ({mot.alpha:.3f}, {mot.delta:.1f}), not the '
                     'printed corner; the tip reading (row above) does'),
            ]
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    errors = {}
    for inv in ('none', 'beam', 'system'):
        res, m = load_scenario('ch3_inversion', [f'controller.inversion={inv}']).run()
        ax[0].plot(res.t, res.theta_t[0], label=f'{inv} inversion')
        ax[1].plot(res.t, res.reference[:, 0] - res.theta_t[0], label=inv)
        errors[inv] = float(m['max_tracking_error'][0])
    rows.append(Row('system inversion: max tracking error (rad)', 'p. 72', '< 2e-5',
                    errors['system'], below=2e-5))
    ax[0].plot(res.t, res.reference[:, 0], 'k--', lw=1, label='reference')
    ax[0].set_ylabel('tip angle (rad)')
    ax[1].set_ylabel('error (rad)')
    ax[1].set_xlabel('time (s)')
    ax[0].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle('Fig. 3.13-3.14: inversion on the single-mass plant, (9, 1600) trajectory')
    fig.tight_layout()
    save_figure(fig, out / 'ch3_inversion.png')
    plt.close(fig)
    more = [('centre rule (area centroid of the region)',
             f'({centre.alpha:.3f}, {centre.delta:.1f})'),
            ('no inversion: max tracking error (rad)', errors['none']),
            ('beam inversion only: max tracking error (rad)', errors['beam'])]
    rows += _ch3_nominal_experiments()
    rows += _ch3_payload_changes(out)
    return ('# Chapter 3\n\nCarbon-fibre arm, 60.82 g, θf = 1 rad in tf = 1 s, Vt = 1.2 V, '
            'Km = 0.226 N m/V (the value the chapter uses; see ../chapter3.md).\n\n'
            + table(rows) + extras(more)
            + '\n![Fig. 3.7](ch3_feasibility_region.png)\n'
            + ''.join(f'![{fig_no}](ch3_trajectory_{rule}.png)\n'
                      for rule, fig_no in shown.items())
            + '![Fig. 3.12](ch3_trajectory_selected.png)\n'
            '![Figs. 3.13-3.14](ch3_inversion.png)\n'
            '![Figs. 3.20-3.21](ch3_payload.png)\n')


def _ch3_nominal_experiments() -> list[Row]:
    """Figs. 3.15-3.19 (section 3.5.1, experiments at 60.82 g): four references on the rig.

    The thesis shows these on the rig and prints no number; each row puts its words (or
    what its figure's axes show) beside flexarm's model of the same experiment: the scenario
    of Figs. 3.13-3.14 (motor PD, a = 0.00888 s, 60.82 g) run 3 s with the ramp of slope
    1 rad/s (Fig. 3.15), the (9, 1600) polynomial as the motor reference (3.16), with the
    beam inversion (3.6) (3.17) and the system inversion (3.8) (3.18).  Read from each run:
    the largest beam deflection theta_m - theta_t, the lag of an angle behind its reference
    where both cross 0.5 rad, the tip's oscillation after the move (half peak-to-peak,
    t > 1.2 s) and the largest |theta_tr - theta_t| (Fig. 3.19's lower plot).  Values under
    1e-9 rad are round-off (the inversion is exact on this model) and printed as such.
    """
    from flexarm_core.metrics import residual_vibration
    from flexarm_core.scenario import load_scenario
    runs = {}
    for key, over in (('ramp', ['reference={type: ramp, target: 1.0, slope: 1.0, t0: 0.1}',
                                'controller.inversion=none']),
                      ('poly', ['controller.inversion=none']),
                      ('beam', ['controller.inversion=beam']),
                      ('system', ['controller.inversion=system'])):
        res, _ = load_scenario('ch3_inversion', over + ['duration=3.0']).run()
        t, tip, mot, ref = res.t, res.theta_t[0], res.theta_m[0], res.reference[:, 0]
        cross = float(t[np.argmax(ref >= 0.5)])
        runs[key] = dict(deflection=float(np.max(np.abs(mot - tip))),
                         tip_lag=float(t[np.argmax(tip >= 0.5)]) - cross,
                         motor_lag=float(t[np.argmax(mot >= 0.5)]) - cross,
                         residual=float(residual_vibration(t, tip, 1.2)),
                         error=float(np.max(np.abs(ref - tip))))

    small = small_value
    rig = ("a rig measurement; flexarm's value is its model of the same experiment (single "
           'mass, no friction, no noise)')
    src = 'p. 73-76, Fig. 3.{}'
    r, q, b, y = runs['ramp'], runs['poly'], runs['beam'], runs['system']
    return [
        Row('Fig. 3.15 (experiments): the ramp, largest beam deflection (rad)',
            src.format(15), 'big, near the linear-nonlinear limit (0.2 rad, (3.26))',
            r['deflection'], note=rig + f'; {r["deflection"] / 0.2:.0%} of the 0.2 rad limit',
            status='rig', kind='rig'),
        Row('Fig. 3.15 (experiments): the ramp, lag of the motor angle behind its reference '
            'at 0.5 rad (s)', src.format(15),
            "a lag, not negligible (the actuator loop's second order (3.3))", r['motor_lag'],
            note=rig, status='rig', kind='rig'),
        Row('Fig. 3.16 (experiments): the 4th-order polynomial without inversion, tip '
            "oscillation after the move (rad), the ramp's beside", src.format(16),
            'no benefit from the smoother reference', q['residual'],
            note=rig + f'; the ramp: {r["residual"]:.3g} rad (the (9, 1600) polynomial '
                       'accelerates harder than the ramp)', status='rig', kind='rig'),
        Row('Fig. 3.17 (experiments): beam inversion (3.6), largest tip error abs(θtr − θt) '
            "(rad) and the tip's lag at 0.5 rad", src.format(17),
            'outstanding tracking, still some lag',
            f'{b["error"]:.3g} rad, lag {b["tip_lag"] * 1e3:.0f} ms', note=rig, status='rig',
            kind='rig'),
        Row('Fig. 3.18 (experiments): system inversion (3.8), tip oscillation after the move '
            "(rad) and the tip's lag at 0.5 rad", src.format(18),
            'oscillation cancelled to a great extent, the lag corrected',
            f'{small(y["residual"], ".2g")} rad, lag {y["tip_lag"] * 1e3:.0f} ms', note=rig,
            status='rig', kind='rig'),
        Row('Fig. 3.19 (experiments): largest tip error abs(θtr − θt) of the ramp / '
            'polynomial / beam inversion / system inversion (rad)', src.format(19),
            'ramp and polynomial up to 0.2-0.25, the inversions small (read from the lower '
            'plot, axis 0-0.25 rad)',
            ' / '.join(small(x['error'], '.3g') for x in (r, q, b, y)), note=rig, status='rig',
            kind='rig')]


def _ch3_payload_changes(out: Path) -> list[Row]:
    """Figs. 3.20-3.21 (section 3.5.2, experiments): the inversion for 60 g on other payloads.

    The thesis measures these on the rig; flexarm runs its model (the scenario of Figs.
    3.13-3.14, run 3 s as the figure): the system inversion designed for 60.82 g played on
    plants of 20, 54, 66 and 100 g (the legend's masses: 21.34 and 99.82 g, and 60 g +- 10 %),
    and the trajectories the thesis redesigns for 21.34 g (alphaM = 13, deltaM = 7000) and
    99.82 g (8, 1000) with the inversion for their own payload.  The oscillation is read as
    the half peak-to-peak of the tip after the move (t > 1.1 s).
    """
    from flexarm_core.errors import InfeasibleError
    from flexarm_core.metrics import residual_vibration
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import load_scenario
    from flexarm_core.trajectory import (ArmLimits, feasibility, peak_voltage,
                                         PolynomialTrajectory)
    rows = []
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    amp = {}
    for m in (0.02134, 0.054, 0.066, 0.09982):
        res, _ = load_scenario('ch3_inversion', [f'payload={m}', 'duration=3.0',
                                                 'controller.payload=0.06082']).run()
        amp[m] = float(residual_vibration(res.t, res.theta_t[0], 1.1))
        ax[0].plot(res.t, res.theta_t[0], label=f'mt = {m * 1e3:g} g')
    ax[0].plot(res.t, res.reference[:, 0], 'k--', lw=1, label='reference')
    measured = ("measured on the thesis' rig; flexarm's value is its model's (the inversion's "
                'mismatch alone: no friction, no noise)')
    for m in (0.02134, 0.09982):
        rows.append(Row(f'Fig. 3.20 (experiments): oscillation after the move with the 60 g '
                        f'inversion, plant {m * 1e3:g} g (rad)', 'p. 77, Fig. 3.20',
                        'about 0.2 (read: 0.13-0.3)', amp[m],
                        status='reproduced' if 0.2 / 1.5 <= amp[m] <= 0.3 else 'differs',
                        note=measured, kind='rig'))
    for m in (0.054, 0.066):
        rows.append(Row(f'Fig. 3.20 (experiments): oscillation after the move with the 60 g '
                        f'inversion, plant {m * 1e3:g} g (60 g ± 10 %) (rad)',
                        'p. 77, Fig. 3.20', '0.02-0.03', amp[m],
                        status='reproduced' if 0.02 <= amp[m] <= 0.03 else 'differs',
                        note=measured, kind='rig'))
    carbon = load_platform('carbon_fibre')
    for m, (al, de) in ((0.02134, (13.0, 7000.0)), (0.09982, (8.0, 1000.0))):
        res, _ = load_scenario('ch3_inversion', [
            f'payload={m}', f'controller.payload={m}', f'reference.alpha={al}',
            f'reference.delta={de}']).run()
        ax[1].plot(res.t, res.theta_t[0], label=f'mt = {m * 1e3:g} g, ({al:g}, {de:g})')
        # the chapter's own rule: a trajectory inside the feasibility region of its payload,
        # with flexarm's (3.26) limit and with the printed one (21.65 rad/s^2 at 60.82 g,
        # scaled as 1/m like the formula; ../chapter3.md)
        ours_lim = ArmLimits.for_platform(carbon, m, vt=1.2, km=0.226)
        printed_lim = replace(ours_lim, alpha_material=21.65 * 0.06082 / m)
        for reading, lim in (("flexarm's (3.26) limit", ours_lim),
                             ('the printed (3.26) limit, 21.65 rad/s² at 60.82 g', printed_lim)):
            try:
                reg = feasibility(al, 1.0, 1.0, lim)
                inside = reg.delta_min <= de <= reg.delta_max
                ours = f'δM in ({reg.delta_min:.0f}, {reg.delta_max:.0f}) at αM = {al:g}'
                vpk = peak_voltage(PolynomialTrajectory(al, de, 1.0, 1.0), lim)
                why = f'δM = {de:g} lies outside: ' + (
                    reg.delta_min_bound if de < reg.delta_min else reg.delta_max_bound
                    + f' (its peak command is {vpk:.3g} V)')
            except InfeasibleError as exc:
                inside, ours, why = False, f'αM = {al:g} infeasible', str(exc)
            rows.append(Row(f'Fig. 3.21 (experiments): the trajectory ({al:g}, {de:g}) chosen '
                            f'for {m * 1e3:g} g, in the feasibility region of that payload '
                            f'(Vt = 1.2 V, {reading})', 'p. 77, Fig. 3.21',
                            'a valid reference (inside the region, section 3.3.5)', ours,
                            status='reproduced' if inside else 'differs',
                            note=unless(inside, why) + (
                                '' if m != 0.09982 else
                                ('; ' if not inside else '') + 'p. 66 names (8, 1000) "for '
                                'the 60 g payload"; Fig. 3.21 shows it on 99.82 g, the reading '
                                'used here (an interpretation)')))
    ax[0].set_title('Fig. 3.20: the inversion for 60.82 g on other payloads', fontsize=9)
    ax[1].set_title('Fig. 3.21: trajectories redesigned for the actual payloads', fontsize=9)
    finish_tip_axes(fig, ax, out / 'ch3_payload.png', 7)
    return rows
