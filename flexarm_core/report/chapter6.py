"""Chapter 6 page: wave, force and linear controllers beside the thesis (chapter 6)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from flexarm_core.plotting import pyplot, save_figure
from flexarm_core.report.page import finish_tip_axes, Row, small_value, table, unless


def chapter6(out: Path) -> str:
    """Table 6.1 and the wave schemes on the nonlinear glass-fibre arm (Figs. 6.10, 6.15)."""
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import scenario_from_dict

    def scenario(ctrl: dict[str, Any], ref: dict[str, Any], damping: str,
                 duration: float = 25.0, payload: float = 0.04376,
                 model: str = 'nonlinear') -> Any:
        return scenario_from_dict(dict(
            platform='glass_fibre', km='thesis', payload=payload,
            model={'type': model, 'damping_mode': damping, 'substeps': 2},
            sample_time=0.002, duration=duration, reference=ref, sensors={'encoder': False},
            controller={'a': 0.02, 'compensate_coupling': True, **ctrl, 'type': 'wave'}))

    wc = scenario({'mode': 'absorb'}, dict(type='step', target=1.0),
                  'relative').build_controller().status()
    t61 = 'Table 6.1, p. 152'
    rows = [Row('wave-absorb model mass m (g; kg m² for the 1 m link)', t61, 43.8,
                round(wc['m'] * 1e3, 2), 5e-3),
            Row('k = α m (N/m)', t61, 0.3850, wc['k'], 5e-3),
            Row('c = √(k m) (N s/m)', t61, 0.0169, wc['c'], 5e-3, status='not reproducible',
                note=f'the printed formula gives {wc["c"]:.4g}; the printed number is k m = '
                     f'{wc["k"] * wc["m"]:.4g} (THESIS-NOTES); flexarm uses √(k m)')]
    nl = load_platform('glass_fibre').nonlinear
    offset = nl.xi / np.sqrt(nl.alpha)       # xi/w0 x the 1 rad move, see the note
    momentum = (f'with the damper on the absolute tip velocity the ground takes the momentum '
                f'm l² ξ Δθt, so the integral of G_coup no longer vanishes and the tip stops '
                f'short by ξ/ω0 Δθ = {offset:.4f} rad whatever the input')
    # the step's error against the actuator's a and G1's damping (what was varied to find
    # why it is half the printed ~0.012)
    step_ref = dict(type='step', target=1.0)
    tip_x1 = {'mode': 'absorb', 'x1': 'tip_sensor'}
    by_a = {a_m: abs(float(scenario(dict(tip_x1, a=a_m), step_ref, 'relative').run()[1][
        'steady_state_error'][0])) for a_m in (0.01, 0.04)}
    by_c = {lab: abs(float(scenario(dict(tip_x1, **cfg), step_ref, 'relative').run()[1][
        'steady_state_error'][0])) for lab, cfg in (('0.5 √(k m)', {'c_factor': 0.5}),
                                                    ('2 √(k m)', {'c_factor': 2.0}),
                                                    ('the printed 0.0169', {'c': 0.0169}))}
    step_cause = ("the error grows with the slope as the thesis says; the step's is half the "
                  'printed value.  Varied: the motor loop, a = 0.01 / 0.04 s: '
                  f'{by_a[0.01]:.2g} / {by_a[0.04]:.2g} rad (a = 0.02 s here); the damping of '
                  'G1: ' + ', '.join(f'{v:.2g} rad at c = {k}' for k, v in by_c.items())
                  + ': none reaches 0.012 (the absolute-damping reading gives 0.015 by '
                  'another mechanism, rows below); cause not identified')
    notes = {
        ('tip_sensor', 'relative'): step_cause,
        ('tip_sensor', 'absolute'): momentum,
        ('estimate', 'relative'): 'with the gauge estimate the returning wave is exact and no '
                                  'error is left whatever the slope (../chapter6.md)',
        ('estimate', 'absolute'): momentum,
        ('force', 'absolute'): momentum,
    }
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    store: dict[tuple[str, str, str], Any] = {}
    nl_err: dict[tuple[str, str], float] = {}
    cases = (('wave-absorb, X1 = tip position (interpretation: the camera)',
              {'mode': 'absorb', 'x1': 'tip_sensor'}, axes[0]),
             ('wave-absorb, X1 = strain-gauge tip estimate',
              {'mode': 'absorb', 'x1': 'estimate'}, None),
             ('force waves', {'mode': 'force'}, axes[1]))
    for damping, reading in (('relative', 'relative damping (interpretation)'),
                             ('absolute', 'absolute damping (2.67) as printed')):
        for name, ctrl, ax in cases:
            note = notes.get((ctrl.get('x1', 'force'), damping), '')
            for slope in (0.1, 0.5, 2.5, None):
                ref = dict(type='step', target=1.0) if slope is None else \
                    dict(type='ramp', target=1.0, slope=slope)
                res, m = scenario(ctrl, ref, damping).run()
                lab = 'step' if slope is None else f'p = {slope}'
                if damping == 'relative' and ctrl.get('x1') != 'estimate':
                    store[ctrl.get('x1', 'force'), damping, lab] = res
                if ax is not None and damping == 'relative':
                    ax.plot(res.t, res.theta_t[0], label=lab)
                err = float(m['steady_state_error'][0])
                if damping == 'relative':
                    nl_err[ctrl.get('x1', 'force'), lab] = err
                q = f'{name}, {reading}, {lab}: steady-state error (rad)'
                if 'force' in name:
                    rows.append(Row(q, 'p. 158, Fig. 6.15', '0', err, below=1e-6, note=note))
                elif slope is None:
                    # "around 0.012", two digits: 0.0115-0.0125 rad
                    ok = 0.0115 <= abs(err) <= 0.0125
                    rows.append(Row(q, 'p. 153, Fig. 6.10', '~0.012 (0.0115-0.0125)', abs(err),
                                    status='reproduced' if ok else 'differs', note=note))
                else:
                    rows.append(Row(q, 'p. 153, Fig. 6.10', '< 1e-3', err, below=1e-3,
                                    note=note))
    for ax, title in zip(axes, ('wave-absorb (X1 = tip position), relative damping',
                                'force waves, relative damping')):
        ax.set_title(title, fontsize=9)
        ax.set_ylabel('θt (rad)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    save_figure(fig, out / 'ch6_nonlinear.png')
    plt.close(fig)
    head = ('# Chapter 6\n\nGlass-fibre arm with its nonlinear model (2.67) (Table 2.6), '
            '43.76 g, the step and ramps of slope p (rad/s) to 1 rad, 25 s.  Two '
            'interpretations are labelled: the damping of (2.67) acting on the velocity '
            'relative to the rotating beam (the printed term is on the absolute tip velocity, '
            'computed beside it), and X1 = the tip position (the thesis measures the tip with '
            'cameras to verify manoeuvres; the ROS graph has only the strain-gauge '
            'estimate, computed beside it).  Figs. 6.1-6.5 and 6.13 are schemes and block '
            'diagrams (the controllers of flexarm_core/control/wave.py implement them).  '
            "Section 6.6 (Figs. 6.18-6.25) is the experiments on the rig: each figure's claim "
            '(read from the text and the legends: the traces are not in the text) is a row of '
            "status rig with flexarm's simulation of the same experiment beside it, never "
            'counted as reproduced; the rig runs do not print their references, so the '
            "simulations take those of the thesis' simulation figures (named in each row).\n\n")
    keep: dict[str, Any] = {}
    rows += _ch6_linear(out)
    rows += _ch6_force(out, scenario, keep)
    rows += _ch6_waves(out, scenario, store)
    rows += _ch6_rig(scenario, nl_err, keep['fig_6_14'])
    return (head + table(rows) + '\n![Figs. 6.10, 6.15](ch6_nonlinear.png)\n'
            + '\n![Figs. 6.6-6.8](ch6_linear.png)\n'
            + '\n![Figs. 6.14, 6.17](ch6_force.png)\n'
            + '\n![Figs. 6.9, 6.11, 6.12, 6.16](ch6_waves.png)\n')


def _ch6_waves(out: Path, scenario: Callable[..., Any],
               store: dict[tuple[str, str, str], Any]) -> list[Row]:
    """Figs. 6.9, 6.11, 6.12 and 6.16: the waves of the nonlinear glass arm, relative damping.

    The runs of Figs. 6.10 and 6.15 (1 rad; ramps of slope p and the step; 25 s).  The
    launch wave asked for is A_d = X_trgt/2 (the reference halved); the controller's returning
    wave is B0 = theta_rm - A_d (the motor reference is launch plus returning wave), the
    launch wave it computes A0 = X0 - B0 with X0 = theta_m (6.5); for the force waves (6.8)
    B = theta_rm - A_d likewise.  At rest both must equal X_trgt/2 (6.6).  Fig. 6.12: the
    second manoeuvre at 14 s after the step (X1 = tip position, as the thesis needs it: "a
    sensor that reads the actual position of the tip").
    """
    rows: list[Row] = []
    labels = ('p = 0.1', 'p = 0.5', 'p = 2.5', 'step')
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(8, 13))
    lags, peaks, finals = {}, {}, {}
    for i, lab in enumerate(labels):
        res = store['tip_sensor', 'relative', lab]
        t = res.t
        launch = res.reference[:, 0] / 2
        back = res.motor_reference[0] - launch
        calc = res.theta_m[0] - back
        # the computed launch wave's delay behind the asked one, where it crosses X_trgt/4
        lags[lab] = float(t[np.argmax(calc >= 0.25)] - t[np.argmax(launch >= 0.25)])
        peaks[lab] = float(np.max(res.theta_t[0]) - 1.0)
        finals[lab] = float(back[-1] - 0.5)
        shown = t <= 10.0
        col = f'C{i}'
        axes[0].plot(t[shown], launch[shown], col, lw=1.6, alpha=0.5)
        axes[0].plot(t[shown], calc[shown], col + '--', lw=0.8)
        axes[0].plot(t[shown], back[shown], col + ':', lw=1.0, label=lab)
    ramps = labels[:3]
    late = max(lags[lab] for lab in ramps)
    rows.append(Row("Fig. 6.9: wave absorb, the computed launch wave (6.5)'s delay behind the "
                    'one asked for, ramps p = 0.1 / 0.5 / 2.5 (s)', 'p. 151-152, Fig. 6.9',
                    "almost imperceptible (read: under 1 % of the figure's 10 s, a line width)",
                    ' / '.join(f'{lags[lab]:.3g}' for lab in ramps),
                    status='reproduced' if late < 0.1 else 'differs',
                    note=unless(late < 0.1, 'the computed launch wave lags visibly')))
    calm = all(peaks['p = 0.1'] < peaks[lab] for lab in labels[1:])
    rows.append(Row('Fig. 6.9: tip overshoot on arrival, p = 0.1 / 0.5 / 2.5 / step (rad)',
                    'p. 152, Fig. 6.9', 'residual oscillation on arrival except for p = 0.1, '
                    'the least demanding ramp (the smallest)',
                    ' / '.join(f'{peaks[lab]:.3g}' for lab in labels),
                    status='reproduced' if calm else 'differs',
                    note=unless(calm, 'a steeper reference arrives calmer than p = 0.1')))
    grows = abs(finals['p = 0.1']) < abs(finals['p = 2.5']) < abs(finals['step'])
    rows.append(Row('Fig. 6.9: final returning wave minus X_trgt/2 (6.6), p = 0.1 / 0.5 / '
                    '2.5 / step (rad)', 'p. 152, Fig. 6.9',
                    'a small error when the input is demanding',
                    ' / '.join(f'{finals[lab]:.3g}' for lab in labels),
                    status='reproduced' if grows else 'differs',
                    note=unless(grows, 'the error does not grow with the steepness')))
    axes[0].set_title('Fig. 6.9: wave absorb, X1 = tip position; launch asked (thick), '
                      'computed (dashed), returning (dotted)', fontsize=9)
    axes[0].set_ylabel('wave (rad)')
    # Fig. 6.16: the force waves of the same references
    worst = 0.0
    for i, lab in enumerate(labels):
        res = store['force', 'relative', lab]
        launch = res.reference[:, 0] / 2
        back = res.motor_reference[0] - launch
        worst = max(worst, abs(float(back[-1]) - 0.5))
        shown = res.t <= 10.0
        axes[1].plot(res.t[shown], (res.theta_m[0] - back)[shown], f'C{i}--', lw=0.8)
        axes[1].plot(res.t[shown], back[shown], f'C{i}:', lw=1.0, label=lab)
    rows.append(Row('Fig. 6.16: force waves, largest final abs(B - X_trgt/2) over p = 0.1 / '
                    '0.5 / 2.5 / step (rad)', 'p. 158, Fig. 6.16, (6.6)',
                    'the waves meet X_trgt/2 at rest', worst, below=1e-6,
                    note=unless(worst < 1e-6, 'a returning wave ends off X_trgt/2')))
    axes[1].set_title('Fig. 6.16: force waves (6.8): A (dashed), B (dotted)', fontsize=9)
    axes[1].set_ylabel('wave (rad)')
    # Fig. 6.12: the second manoeuvre at 14 s
    step = dict(type='step', target=1.0)
    res, met = scenario({'mode': 'absorb', 'x1': 'tip_sensor', 'second_move_at': 14.0}, step,
                        'relative').run()
    first = store['tip_sensor', 'relative', 'step']
    before = float(first.theta_t[0][int(np.searchsorted(first.t, 14.0))] - 1.0)
    after = float(met['steady_state_error'][0])
    rows.append(Row('Fig. 6.12: wave absorb, step, second manoeuvre at 14 s: steady-state '
                    f'error (rad) [before it: {before:.4g}]', 'p. 155, Fig. 6.12',
                    '< 1e-3 (the second move behaves as linear; p. 153: mild moves err < 0.001)',
                    after, below=1e-3,
                    note=unless(abs(after) < 1e-3, 'the second move leaves the error')))
    axes[2].plot(first.t, first.theta_t[0], lw=0.8, label='one manoeuvre')
    axes[2].plot(res.t, res.theta_t[0], label='second manoeuvre at 14 s')
    axes[2].set_ylim(0.98, 1.02)
    axes[2].set_title('Fig. 6.12 (zoom): wave absorb, step, X1 = tip position', fontsize=9)
    axes[2].set_ylabel('θt (rad)')
    # Fig. 6.11: a linear element (J_a = m l^2, k_a = J_a alpha, the arm's own nominal
    # values: "parameters approximately match those of the real system") between the motor
    # and the nonlinear beam, X1 at its far end (c_e = k_a)
    from flexarm_core.metrics import residual_vibration, settling_time
    from flexarm_core.platforms import load_platform
    glass = load_platform('glass_fibre')
    m_t = glass.nonlinear.payload                  # Table 2.6: 43.76 g, alpha at that mass
    j_a = m_t * glass.link.length ** 2
    k_a = j_a * glass.nonlinear.alpha
    chain, met_c = scenario({'mode': 'absorb', 'm': j_a, 'k': k_a, 'c_e': k_a}, step,
                            'relative', payload=m_t, model='nonlinear_chain').run()
    err_c = float(met_c['steady_state_error'][0])
    err_p = float(first.theta_t[0][-1] - 1.0)
    rows.append(Row('Fig. 6.11: wave absorb, step, a linear element between the motor and '
                    f'the nonlinear beam: steady-state error (rad) [without it: {err_p:.3g}]',
                    'p. 154, Fig. 6.11', 'eliminated (read: under 5 % of the error without '
                    'the element)', err_c, below=0.05 * abs(err_p),
                    note=unless(abs(err_c) < 0.05 * abs(err_p), 'the element leaves most of '
                                'the error')))
    ts_p = float(settling_time(first.t, first.theta_t, 1.0, 0.0)[0])
    ts_c = float(settling_time(chain.t, chain.theta_t, 1.0, 0.0)[0])
    amp = {lo: float(residual_vibration(chain.t[chain.t < lo + 5], chain.theta_t[0][
        chain.t < lo + 5], lo)) for lo in (10.0, 20.0)}
    rows.append(Row('Fig. 6.11: settling (2 %) without / with the linear element (s)',
                    'p. 154, Fig. 6.11', 'slightly more oscillatory before settling',
                    f'{ts_p:.3g} / {ts_c:.3g}', status='reproduced' if ts_c > ts_p else
                    'differs', note=(f'more oscillatory and decaying slowly: half peak-to-peak '
                                     f'{amp[10.0]:.2g} rad over 10-15 s, {amp[20.0]:.2g} rad '
                                     'over 20-25 s') if ts_c > ts_p else 'the chain settles '
                    'first'))
    axes[3].plot(first.t, first.theta_t[0], lw=0.8, label='nonlinear beam alone')
    axes[3].plot(chain.t, chain.theta_t[0], label='behind a linear element')
    axes[3].set_ylim(0.98, 1.02)
    axes[3].set_title('Fig. 6.11 (zoom): wave absorb, step, added linear element', fontsize=9)
    axes[3].set_ylabel('θt (rad)')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_xlabel('t (s)')
    fig.tight_layout()
    save_figure(fig, out / 'ch6_waves.png')
    plt.close(fig)
    return rows


def _ch6_force(out: Path, scenario: Callable[..., Any],
               keep: dict[str, Any] | None = None) -> list[Row]:
    """Figs. 6.14 and 6.17: force waves (6.8) on the nonlinear glass arm, relative damping.

    Fig. 6.14: the wave impedance Z at 2, √2, 1, 1/√2 and 1/2 times √(k m), 43.76 g.
    Fig. 6.17: Z = √(k m) designed for 43.8 g, plant payloads 20-200 g.  The figures do not
    print their reference; both use the step to 1 rad (Fig. 6.15's s = ∞), run 25 s (the
    steady-state error is read at the end, as in Fig. 6.15's rows) and plotted over the
    figures' 10 s.
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    step = dict(type='step', target=1.0)
    factors = (2.0, 2 ** 0.5, 1.0, 2 ** -0.5, 0.5)
    labels = ('2√(k m)', '√(2 k m)', '√(k m)', '√(k m / 2)', '√(k m) / 2')
    settle, over, errs = [], [], []
    for zf, lab in zip(factors, labels):
        res, met = scenario({'mode': 'force', 'z_factor': zf}, step, 'relative').run()
        settle.append(float(met['settling_time'][0]))
        over.append(float(met['overshoot'][0]) * 100)
        errs.append(abs(float(met['steady_state_error'][0])))
        shown = res.t <= 10.0
        axes[0].plot(res.t[shown], res.theta_t[0][shown], label=f'Z = {lab}')
    i = factors.index(2 ** -0.5)
    ok = _best_of(settle, over, i)
    if keep is not None:
        keep['fig_6_14'] = (settle, over, errs)
    rows = [Row('Fig. 6.14: force waves, settling (s) / overshoot (%) at Z = 2, √2, 1, 1/√2, '
                '1/2 × √(k m), 43.76 g, step (interpretation: the reference is not printed)',
                'p. 158, Fig. 6.14',
                'best (minimum overshoot, lowest settling) at Z = √(k m / 2)',
                ', '.join(f'{a:.3g} / {b:.2f}' for a, b in zip(settle, over)),
                status='reproduced' if ok else 'differs',
                note=unless(ok, 'Z = √(k m / 2) is not within 2 % of the best settling time '
                            'with less overshoot than the faster choices')),
            Row('Fig. 6.14: force waves, largest steady-state error over the five Z (rad)',
                'p. 158, (6.8)', 'the tip ends on the target', max(errs), below=1e-6,
                note=unless(max(errs) < 1e-6, 'an impedance leaves an error'))]
    payloads = (0.02, 0.0438, 0.06, 0.1, 0.2)
    settle_m, over_m, errs_m = [], [], []
    for m in payloads:
        res, met = scenario({'mode': 'force', 'model_payload': 0.0438}, step, 'relative',
                            payload=m).run()
        settle_m.append(float(met['settling_time'][0]))
        over_m.append(float(met['overshoot'][0]) * 100)
        errs_m.append(abs(float(met['steady_state_error'][0])))
        shown = res.t <= 10.0
        axes[1].plot(res.t[shown], res.theta_t[0][shown], label=f'mt = {m * 1e3:g} g')
    nominal = payloads.index(0.0438)
    lighter = over_m[0] > over_m[nominal]
    heavier = all(settle_m[j] > settle_m[nominal] for j in (3, 4))
    rows += [Row('Fig. 6.17: force waves designed for 43.8 g, overshoot at 20 g / 43.8 g (%)',
                 'p. 158, Fig. 6.17', 'smaller masses exhibit higher overshoot than nominal',
                 f'{over_m[0]:.2f} / {over_m[nominal]:.2f}',
                 status='reproduced' if lighter else 'differs',
                 note=unless(lighter, 'the 20 g arm overshoots less than the nominal one')),
             Row('Fig. 6.17: settling (2 %) at 43.8 / 100 / 200 g (s)', 'p. 158, Fig. 6.17',
                 'bigger masses need more time to settle the payload',
                 ' / '.join(f'{settle_m[j]:.3g}' for j in (nominal, 3, 4)),
                 status='reproduced' if heavier else 'differs',
                 note=unless(heavier, 'a heavier payload settles first')),
             Row('Fig. 6.17: largest steady-state error over 20-200 g (rad)', 'p. 158, Fig. 6.17',
                 'every payload ends on the target', max(errs_m), below=1e-6,
                 note=unless(max(errs_m) < 1e-6, 'a payload does not reach the target'))]
    axes[0].set_title('Fig. 6.14: force waves, wave impedance Z, 43.76 g, step', fontsize=9)
    axes[1].set_title('Fig. 6.17: force waves for 43.8 g, plant payloads, step', fontsize=9)
    finish_tip_axes(fig, axes, out / 'ch6_force.png', 8)
    return rows


def _best_of(settle: list[float], over: list[float], i: int) -> bool:
    """Whether choice ``i`` is the best (the reading of Figs. 6.6 and 6.14).

    Within 2 % of the least settling time, overshooting less than every choice that settles
    faster.
    """
    faster = [j for j in range(len(settle)) if settle[j] < settle[i]]
    return settle[i] <= 1.02 * min(settle) and all(over[i] < over[j] for j in faster)


def _best_note(settle: list[float], over: list[float], i: int, names: list[str],
               best_name: str) -> str:
    """Whether choice ``i`` is the best (:func:`_best_of`), and if not which settles first."""
    if _best_of(settle, over, i):
        return f'the best is {best_name}, as the text says'
    j = int(np.argmin(settle))
    return (f'the fastest to settle is {names[j]} × √(k m) ({settle[j]:.3g} s, '
            f'{over[j]:.2f} % overshoot); {best_name} takes {settle[i]:.3g} s with '
            f'{over[i]:.2f} %: not the best here (cause not found; the reference of the rig '
            'runs is not printed)')


def _ch6_rig(scenario: Callable[..., Any], nl_err: dict[tuple[str, str], float],
             fig_6_14: tuple[list[float], list[float], list[float]]) -> list[Row]:
    """Section 6.6: the rig experiments (Figs. 6.18-6.25), flexarm's simulation beside each.

    Linear system (6.6.1, the carbon arm, "mt = 60 g"): wave absorb at five dampers
    c = 1/2, 1/√2, 1, √2, 2 × √(k m) (Fig. 6.18) and c = √(k m) at 44-200 g (Fig. 6.19);
    force waves at five impedances Z (Fig. 6.20) and the best Z at 44-200 g (Fig. 6.21).
    The rig's reference is not printed: the 1 rad in 1 s ramp of Figs. 6.6-6.8.  Nonlinear
    system (6.6.2, the glass arm, 44 g): wave absorb and force waves on ramps of slope
    s = 1/10, 1/4, 1/2, 2 rad/s and the step to 1 rad (Figs. 6.22-6.23), force waves at five
    Z (Fig. 6.24: the experiment of Fig. 6.14, its simulation reused) and Z designed for
    44 g at 44 / 60 / 101 g (Fig. 6.25); the references of Figs. 6.10 and 6.15, 25 s, the
    damping relative (the interpretation of chapter 6's rows).  Each row is ``rig``.
    """
    rig = ("rig (the figure's traces are not in the text: its claim is read from the text "
           "and its legend); flexarm's simulation of the same experiment, ")
    factors = (0.5, 2 ** -0.5, 1.0, 2 ** 0.5, 2.0)
    names = '1/2, 1/√2, 1, √2, 2'
    rows: list[Row] = []

    def metrics(met: Any) -> tuple[float, float, float]:
        return (float(met['settling_time'][0]), float(met['overshoot'][0]) * 100,
                abs(float(met['steady_state_error'][0])))

    payloads = (0.044, 0.06, 0.1, 0.15, 0.2)
    small = small_value
    for fig, fig_m, mode, key, best_i, best_name in (
            ('6.18', '6.19', 'absorb', 'c_factor', 2, '√(k m)'),
            ('6.20', '6.21', 'force', 'z_factor', 1, '√(k m / 2)')):
        ms = [metrics(_ch6_carbon({'mode': mode, key: f}, 0.06)[1]) for f in factors]
        settle, over = [m[0] for m in ms], [m[1] for m in ms]
        what = 'damper c of G1(s)' if mode == 'absorb' else 'wave impedance Z'
        rows.append(Row(
            f'Fig. {fig} (rig): {"wave absorb" if mode == "absorb" else "force waves"}, carbon '
            f'arm, 60 g, {what} = {names} × √(k m): settling (s) / overshoot (%)',
            f'p. 161, Fig. {fig}', f'best at {"c" if mode == "absorb" else "Z"} = {best_name}, '
            'as in simulation', ', '.join(f'{a:.3g} / {b:.2f}' for a, b in zip(settle, over)),
            status='rig', kind='rig',
            note=rig + '1 rad in 1 s ramp: ' + _best_note(settle, over, best_i, names.split(
                ', '), best_name)))
        best_f = factors[best_i]
        mp = [metrics(_ch6_carbon({'mode': mode, key: best_f, 'model_payload': 0.06}, m)[1])
              for m in payloads]
        worst = max(m[2] for m in mp)
        rows.append(Row(
            f'Fig. {fig_m} (rig): '
            f'{"wave absorb" if mode == "absorb" else "force waves"} at '
            f'{"c" if mode == "absorb" else "Z"} = {best_name} designed for 60 g, carbon arm at '
            '44 / 60 / 100 / 150 / 200 g: settling (2 %, s), largest steady-state error (rad)',
            f'p. 161, Fig. {fig_m}',
            'robust to the payload, as expected from simulations',
            ' / '.join(f'{m[0]:.3g}' for m in mp) + f'; {small(worst, ".2g")}',
            status='rig', kind='rig',
            note=rig + ('every payload comes to rest on the target' if worst < 1e-3 else
                        'a payload does not reach the target (cause not found)')))
    slopes = ('p = 0.1', 'p = 0.25', 'p = 0.5', 'p = 2', 'step')
    for x1 in ('tip_sensor', 'force'):
        for lab, slope in (('p = 0.25', 0.25), ('p = 2', 2.0)):
            ctrl = {'mode': 'force'} if x1 == 'force' else {'mode': 'absorb', 'x1': x1}
            nl_err[x1, lab] = float(scenario(ctrl, dict(type='ramp', target=1.0, slope=slope),
                                             'relative').run()[1]['steady_state_error'][0])
    ab = [abs(nl_err['tip_sensor', lab]) for lab in slopes]
    fo = [abs(nl_err['force', lab]) for lab in slopes]
    grows = all(b > a for a, b in zip(ab, ab[1:]))
    rows.append(Row(
        'Fig. 6.22 (rig): wave absorb, nonlinear glass arm, 44 g, s = 1/10, 1/4, 1/2, 2 rad/s and '
        'the step: steady-state error (rad)', 'p. 163, Fig. 6.22',
        'wave absorb is not appropriate with geometrical nonlinearities (the error of '
        'Fig. 6.10); the second mode is excited by the step and s = 2',
        ' / '.join(small(v, '.2g') for v in ab), status='rig', kind='rig',
        note=(rig + 'X1 = the tip position: an error that grows with the slope '
              + ('as the text says' if grows else 'does not grow with s')
              + "; the second mode is not in flexarm's nonlinear model (2.67), one mode, "
              'so its spillover is not simulated')))
    i2 = slopes.index('p = 2')
    better = fo[i2] < 0.1 * ab[i2]
    rows.append(Row(
        'Fig. 6.23 (rig): force waves, nonlinear glass arm, 44 g, the same references: '
        'steady-state error (rad), s = 2: force / absorb', 'p. 163, Fig. 6.23',
        'force control reaches the target accurately at s = 2 while wave absorb does not; '
        'the step excites the second mode', ' / '.join(small(v, '.2g') for v in fo)
        + f'; s = 2: {small(fo[i2], ".2g")} / {small(ab[i2], ".2g")}',
        status='rig', kind='rig',
        note=rig + ('force waves end on the target where wave absorb does not'
                    if better else 'force waves do not end closer than wave absorb')))
    settle, over, _ = fig_6_14
    z_order = (2.0, 2 ** 0.5, 1.0, 2 ** -0.5, 0.5)         # Fig. 6.14's order
    rows.append(Row(
        'Fig. 6.24 (rig): force waves, nonlinear glass arm, 44 g, Z = 2, √2, 1, 1/√2, 1/2 × '
        '√(k m): settling (s) / overshoot (%)', 'p. 164, Fig. 6.24',
        'best at Z = √(k m / 2), as in simulation and on the linear rig',
        ', '.join(f'{a:.3g} / {b:.2f}' for a, b in zip(settle, over)), status='rig',
        kind='rig', note=rig + "Fig. 6.14's runs (the step): " + _best_note(
            settle, over, z_order.index(2 ** -0.5), ['2', '√2', '1', '1/√2', '1/2'],
            '√(k m / 2)')))
    mp = [metrics(scenario({'mode': 'force', 'z_factor': 2 ** -0.5, 'model_payload': 0.044},
                           dict(type='step', target=1.0), 'relative', payload=m).run()[1])
          for m in (0.044, 0.06, 0.101)]
    worst = max(m[2] for m in mp)
    rows.append(Row(
        'Fig. 6.25 (rig): force waves at Z = √(k m / 2) designed for 44 g, nonlinear glass arm '
        'at 44 / 60 / 101 g, the step: settling (2 %, s) / overshoot (%); largest '
        'steady-state error (rad)', 'p. 164, Fig. 6.25',
        'robust to the tip mass between the nominal 44 g and 101 g',
        ', '.join(f'{m[0]:.3g} / {m[1]:.2f}' for m in mp) + f'; {small(worst, ".2g")}',
        status='rig', kind='rig',
        note=rig + ('every mass comes to rest on the target' if worst < 1e-3 else
                    'a mass does not reach the target (cause not found)')))
    return rows


def _ch6_carbon(ctrl: dict[str, Any], m: float = 0.06082, **extra: Any) -> Any:
    """Section 6.3.1's run: the single-mass carbon arm, the 1 rad in 1 s ramp, 8 s (absorb)."""
    from flexarm_core.scenario import scenario_from_dict
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=m, model={'type': 'single_mass'},
        sample_time=0.002, duration=8.0, sensors={'encoder': False},
        reference=dict(type='ramp', target=1.0, slope=1.0, t0=0.1),
        controller=dict({'mode': 'absorb', **ctrl}, type='wave', compensate_coupling=True,
                        a=ctrl.get('a', 0.02)), **extra))
    return sc.run()


def _ch6_linear(out: Path) -> list[Row]:
    """Figs. 6.6-6.8: wave absorb on the linear carbon arm (section 6.3.1).

    The single-mass carbon arm, the 1 rad in 1 s ramp, 60.82 g, the damper c of G1(s) at
    0.5, 1, 1.41 and 2 sqrt(k m) (Fig. 6.6), c = sqrt(k m) at 20-200 g (Fig. 6.8), and the
    ideal actuator M(s) = 1 against the motor loop (Fig. 6.7).
    """
    run = _ch6_carbon
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 10), sharex=True)
    factors = (0.5, 1.0, 1.41, 2.0)
    settle, over = [], []
    for cf in factors:
        res, met = run({'c_factor': cf})
        settle.append(float(met['settling_time'][0]))
        over.append(float(met['overshoot'][0]) * 100)
        axes[0].plot(res.t, res.theta_t[0], label=f'c = {cf:g} √(k m)')
    ok = _best_of(settle, over, factors.index(1.0))
    rows = [Row('Fig. 6.6: wave absorb, settling (s) / overshoot (%) at c = 0.5 / 1 / 1.41 / 2 '
                '√(k m), 60.82 g', 'p. 149, Fig. 6.6',
                'best (small overshoot, low settling) at c = √(k m)',
                ', '.join(f'{a:.3g} / {b:.2f}' for a, b in zip(settle, over)),
                status='reproduced' if ok else 'differs',
                note=unless(ok, 'c = √(k m) is not within 2 % of the best settling time with '
                            'less overshoot than the faster choices'))]
    payloads = (0.02, 0.06, 0.1, 0.2)
    finals, rise, settle_m = [], [], []
    for m in payloads:
        res, met = run({}, m)
        th = res.theta_t[0]
        finals.append(abs(float(met['steady_state_error'][0])))
        rise.append(float(res.t[int(np.argmax(th >= 0.98))]))
        settle_m.append(float(met['settling_time'][0]))
        axes[1].plot(res.t, th, label=f'mt = {m:g} kg')
    rows.append(Row('Fig. 6.8: wave absorb, largest steady-state error over 20-200 g (rad)',
                    'p. 149, Fig. 6.8', 'always a steady, vibrationless position',
                    max(finals), below=1e-3,
                    note=unless(max(finals) < 1e-3, 'a payload does not reach the target')))
    later = all(b > a for a, b in zip(rise[1:], rise[2:]))
    rows.append(Row('Fig. 6.8: time to 98 % of the target at 20 / 60 / 100 / 200 g (s)',
                    'p. 149, Fig. 6.8', 'payloads above the nominal reach the target later',
                    ' / '.join(f'{x:.3g}' for x in rise),
                    status='reproduced' if later else 'differs',
                    note=unless(later, 'not later for the heavier payloads')))
    slow_light = settle_m[0] > settle_m[1]
    rows.append(Row('Fig. 6.8: settling (2 %) at 20 g / 60 g (s)', 'p. 149, Fig. 6.8',
                    'the smaller payload takes more time to diminish the oscillation',
                    f'{settle_m[0]:.3g} / {settle_m[1]:.3g}',
                    status='reproduced' if slow_light else 'differs',
                    note=unless(slow_light, 'the 20 g arm settles first on the single-mass '
                                'model')))
    # Fig. 6.7: the ideal actuator M(s) = 1 against the motor loop M(s) = 1/(1 + a s)^2,
    # a = 0.02 s; both loops continuous (analog, exact hold), the ideal one as a = 1e-4 s
    # (|M(j w0) - 1| ~ 2 a w0 = 1.5e-3 at the nominal w0)
    peaks, settles = {}, {}
    for name, a_m in (('ideal actuator, M(s) = 1', 1e-4), ('real actuator, a = 0.02 s', 0.02)):
        res, met = run({'a': a_m, 'inner_loop': 'analog'}, hold='exact')
        peaks[name] = float(met['overshoot'][0]) * 100
        settles[name] = float(met['settling_time'][0])
        axes[2].plot(res.t, res.theta_t[0], '--' if a_m < 0.01 else '-', label=name)
    (p_i, p_r), (s_i, s_r) = tuple(peaks.values()), tuple(settles.values())
    rows += [Row('Fig. 6.7: wave absorb, 60.82 g: overshoot with the ideal / the real actuator '
                 '(%)', 'p. 149, Fig. 6.7', 'the actuator reduces the rising peak',
                 f'{p_i:.3f} / {p_r:.3f}', status='reproduced' if p_r < p_i else 'differs',
                 note=unless(p_r < p_i, 'the real actuator overshoots more')),
             Row('Fig. 6.7: wave absorb, 60.82 g: settling (2 %) with the ideal / the real '
                 'actuator (s)', 'p. 149, Fig. 6.7',
                 'the actuator slightly hampers the draining: more time to attenuate',
                 f'{s_i:.3g} / {s_r:.3g}', status='reproduced' if s_r > s_i else 'differs',
                 note=unless(s_r > s_i, 'the real actuator settles first'))]
    axes[0].set_title('Fig. 6.6: wave absorb, damper c of G1(s), 60.82 g', fontsize=9)
    axes[1].set_title('Fig. 6.8: wave absorb, c = √(k m), payloads', fontsize=9)
    axes[2].set_title('Fig. 6.7: wave absorb, ideal (dashed) and real actuator, 60.82 g',
                      fontsize=9)
    finish_tip_axes(fig, axes, out / 'ch6_linear.png', 8)
    return rows
