"""Chapter 5 page: payload estimation and the adaptive controller (Tables 5.1-5.8)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flexarm_core.plotting import pyplot, save_figure
from flexarm_core.report.page import Row, table, unless


def _estimate(res: Any, model: Any, cfg: Any, history: list | None = None
              ) -> tuple[float, float, float]:
    """Accepted estimate (kg) or nan, time accepted (s) or nan, smallest window std (kg).

    ``history`` (if given) receives (t, mean, std) arrays of the window over the run.
    """
    from flexarm_core.estimation import PayloadEstimator
    est = PayloadEstimator(model, cfg)
    least = np.inf
    trace = []
    for k in range(len(res.t)):
        st = est.update(res.measured_theta_m[:, k], res.measured_g_coup[:, k], res.t[k])
        trace.append((res.t[k], float(st.mean[0]), float(st.std[0])))
        if st.std[0] >= 0:                   # (the initial -2 kg until the window is full)
            least = min(least, float(st.std[0]))
    if history is not None:
        history.append(np.array(trace).T)
    return float(st.payload[0]), float(st.time_accepted[0]), least


def chapter5(out: Path, seeds: int = 200) -> str:
    """Tables 5.1-5.5 (open loop), 5.6 (adaptive gains), 5.7-5.8 (closed loop, noisy gauges)."""
    from flexarm_core.estimation import EstimatorConfig, EstimatorModel
    from flexarm_core.platforms import load_platform
    from flexarm_core.scenario import scenario_from_dict
    p = load_platform('carbon_fibre')
    payloads = [0.02134, 0.06082, 0.09982, 0.15023, 0.19992]
    rows: list[Row] = []
    single = EstimatorModel.single_mass(p.link.length, p.link.stiffness)
    two = EstimatorModel.two_mass(p.link.ei, p.link.length, p.link.mass / 2)
    # (table, page, plant, estimator, label, printed estimates in g)
    tables = [
        ('5.1', 127, 'single_mass', 'single', 'single mass, open loop',
         [20.66, 59.54, 98.16, 148.16, 197.55]),
        ('5.2', 129, 'two_mass', 'single', 'two-mass plant, single-mass estimator',
         [23.36, 62.40, 101.85, 151.46, 200.07]),
        ('5.3', 130, 'two_mass', 'two', 'two-mass plant, two-mass estimator',
         [26.41, 66.95, 104.34, 154.45, 205.62]),
        ('5.4', 131, 'distributed', 'single', '2-mode plant, single-mass estimator',
         [23.75, 67.11, 109.48, 164.13, 217.94]),
        ('5.5', 131, 'distributed', 'two', '2-mode plant, two-mass estimator',
         [23.14, 66.27, 109.98, 162.47, 221.16])]
    causes = {
        '5.1': "the thesis' estimates lie 1.2-3.2 % under the payloads; flexarm's "
               'noise-free single-mass estimate is within 1.2 % of the payload; a torque '
               "reading 1.0 % low with the estimator's c 0.75 % low gives all five thesis-"
               'setup rows within 0.14 points, Km, the window, T, the filter and a sample of '
               'misalignment do not (docs/chapter5.md)',
        '5.2': "the beam mass correction m_e - m_b/4 uses the platform's m_b (not tabled in "
               'chapter 5)',
        '5.3': "the thesis' two-mass estimates lie 3-24 % over the payloads; the estimator's "
               "m1 = m_b/2 is the platform's assumed beam mass",
        '5.4': "the thesis' 2-mode estimates lie 9-11 % over the payloads at 61-200 g, "
               "flexarm's 1-8 % (falling with the payload)",
        '5.5': "the thesis' estimates lie 8-11 % over the payloads"}
    # half the smallest effect these tables show (Table 5.1's estimates lie 1.2-3.2 % under
    # the payloads): a row within it reproduces the thesis' estimate, not just the payload
    # (a 3 % band passed a perfect estimator on 9 of Table 5.1's 10 rows)
    tol = 0.005
    runs: dict[tuple[str, float], Any] = {}
    traces: list[Any] = []
    traces_2mode: list[Any] = []
    accepted_at: dict[tuple[str, str, float], float] = {}
    for table_no, page, plant, kind, label, values in tables:
        source = f'Table {table_no}, p. {page}'
        model = single if kind == 'single' else two
        bm = p.link.mass if (kind == 'single' and plant != 'single_mass') else 0.0
        done: list[tuple[float, float, str, float, float, float]] = []
        converged: dict[float, float] = {}
        for m, thesis_g in zip(payloads, values):
            if (plant, m) not in runs:
                spec: dict[str, Any] = {'type': plant}
                if plant == 'distributed':
                    spec['modes'] = 2
                sc = scenario_from_dict(dict(
                    platform='carbon_fibre', km='thesis', payload=m, model=spec,
                    sample_time=0.002, duration=1.0,
                    reference=dict(type='ramp', target=5.0, slope=1.0),
                    controller=dict(type='motor_pd', a=0.02, compensate_coupling=True),
                    sensors={'encoder': False}))
                runs[plant, m] = sc.run()[0]
            res = runs[plant, m]
            ours_cfg = EstimatorConfig(0.002, wf=10.0, beam_mass=bm,
                                       **({'rule': 'printed', 'window': 40}
                                          if table_no == '5.1' else {}))
            thesis_cfg = EstimatorConfig(0.002, wf=None, beam_mass=bm, rule='printed',
                                         window=40, sigma_m=1e-3)
            for setup, cfg in (('flexarm setup', ours_cfg), ('thesis setup', thesis_cfg)):
                keep = {('5.1', 'thesis setup'): traces,
                        ('5.4', 'flexarm setup'): traces_2mode}.get((table_no, setup))
                hist: list[Any] = []
                est, t_acc, least = _estimate(res, model, cfg, hist)
                if keep is not None:
                    keep += hist
                accepted_at[table_no, setup, m] = t_acc
                if setup == 'flexarm setup':         # the window mean at the end of the run
                    converged[m] = float(hist[0][1][-1]) - bm / 4
                done.append((m, thesis_g, setup, est, t_acc, least))
        cause = causes[table_no]
        if table_no in ('5.4', '5.5'):
            cause = _ch5_open_loop_cause(cause, converged, runs, payloads, p)
        for m, thesis_g, setup, est, t_acc, least in done:
            name = f'Table {table_no} ({label}), {setup}: {m * 1e3:.2f} g, estimate (g)'
            if np.isfinite(est):
                rows.append(Row(f'{name} [accepted at {t_acc:.3f} s; '
                                f'{(est / m - 1) * 100:+.2f} % of the payload]', source,
                                thesis_g, round(est * 1e3, 2), tol, note=cause))
            else:
                rows.append(Row(name, source, thesis_g, 'never accepted in 1 s',
                                status='differs',
                                note='no filter, printed rule (40 estimates, std < 1 g): '
                                     "the window's std never falls below "
                                     f'{least * 1e3:.1f} g in the run (the same setup '
                                     'accepts on the single-mass plant)'))

    def closed_loop(batch: int, noisy: bool = True, **est_cfg: Any) -> Any:
        # Table 5.7's runs: the adaptive PD, a step of 1 rad, every payload `batch` times
        return scenario_from_dict(dict(
            platform='carbon_fibre', km='thesis', payload=0.06082, payloads=payloads,
            batch=batch, model={'type': 'single_mass'}, sample_time=0.002, duration=4.0,
            v_max=20.0, reference=dict(type='step', target=1.0),
            controller=dict(type='adaptive', a=0.02, compensate_coupling=True,
                            estimator=dict(model='single_mass', wf=10.0, **est_cfg)),
            **({'noise': {'strain_variance': 1e-5, 'seed': 11}} if noisy else {})))
    pl = None
    batches = {}
    for setup, est_cfg in (('flexarm setup', {}),
                           ('thesis setup', {'rule': 'printed', 'window': 40,
                                             'sigma_m': 1e-3})):
        sc = closed_loop(seeds, **est_cfg)
        res, _ = sc.run()
        pl = np.array(sc.run_payloads())
        batches[setup] = res.logs['payload'][:, -1]
        if setup == 'flexarm setup':
            closed = (res.t, res.logs['payload'], res.logs['estimate_mean'])
    # the same closed loop without gauge noise (one run per payload): the noise's share
    quiet = closed_loop(1, noisy=False)
    quiet_acc = quiet.run()[0].logs['payload'][:, -1]
    quiet_pl = np.array(quiet.run_payloads())
    rel_quiet = [(float(quiet_acc[quiet_pl == m][0]) / m - 1) * 100 for m in payloads]
    rel_noisy = [(float(np.nanmean(batches['flexarm setup'][pl == m])) / m - 1) * 100
                 for m in payloads]
    shift = [a - b for a, b in zip(rel_noisy, rel_quiet)]
    cause_5_7 = ("the thesis' means lie 0.7-8 % under the payloads, flexarm's over them.  "
                 'Measured: the same loop without gauge noise accepts '
                 f'{min(rel_quiet):+.1f} to {max(rel_quiet):+.1f} % of the payload, with it '
                 f'{min(rel_noisy):+.1f} to {max(rel_noisy):+.1f} %: the noise moves the mean '
                 f'by {np.mean(shift):+.1f} points on average ({min(shift):+.1f} to '
                 f'{max(shift):+.1f})'
                 + (', upwards as for a ratio estimator with noise in its denominator '
                    '(E[1/(D + n)] > 1/D)' if np.mean(shift) > 0 else '') + '.  The '
                 "thesis' estimator reads low without noise too (Table 5.1: 1.2-3.2 % under, "
                 "flexarm's 0.2-1.1 % under): that offset is not flexarm's estimator's; its "
                 'cause is not identified')
    for m, thesis_g in zip(payloads, [19.60, 56.90, 93.62, 148.60, 192.87]):
        for setup, acc in batches.items():
            a = acc[pl == m]
            share = float(np.mean(np.isfinite(a)))
            name = (f'Table 5.7 ({setup}, {seeds} seeds): {m * 1e3:.2f} g, mean estimate (g) '
                    f'[{share * 100:.1f} % of the runs accepted]')
            if share == 0:
                rows.append(Row(name, 'Table 5.7, p. 138', thesis_g, 'never accepted',
                                status='differs',
                                note='the printed rule (40 estimates, std < 1 g) does not '
                                     'accept under the gauge noise of variance 1e-5'))
                continue
            rows.append(Row(name, 'Table 5.7, p. 138', thesis_g,
                            round(float(np.nanmean(a)) * 1e3, 2), tol, note=cause_5_7))
    rows += _ch5_closed_loop_times(out, closed, pl, payloads)
    # Table 5.8: the same estimator on the rig (experiments); flexarm has the simulated loop
    flex = batches['flexarm setup']
    for m, thesis_g in zip(payloads, [19.60, 55.10, 92.22, 149.02, 196.29]):
        rows.append(Row(f'Table 5.8 (experiments): {m * 1e3:.2f} g, estimate (g) [flexarm: the '
                        'simulated closed loop of Table 5.7, flexarm setup]',
                        'Table 5.8, p. 139', thesis_g,
                        round(float(np.nanmean(flex[pl == m])) * 1e3, 2), tol,
                        note="measured on the thesis' rig; flexarm's value is its model's (the "
                             'rig itself is driven through hardware_bridge)', kind='rig'))
    # Table 5.6: the adaptive PD's gains, designed for Mp = 0 and ts = 1 s (p. 133)
    from flexarm_core.control.adaptive import design_pd, recover_design, settling_pole, TABLE_5_6
    ell, c = p.link.length, p.link.stiffness
    sigmas = []
    for m, kpe, kve in TABLE_5_6:
        dk, dv = design_pd(0.02, p.omega0(m), ts=1.0)
        w_row, sigma = recover_design(kpe, kve, 0.02)
        sigmas.append(sigma)
        m_row = c / (w_row ** 2 * ell ** 2)
        why = (f'both printed gains point to a design for {m_row * 1e3:.2f} g '
               '(recover_design), not the listed payload')
        rows.append(Row(f'Table 5.6: {m * 1e3:.2f} g, Kpe', 'Table 5.6, p. 135', kpe,
                        float(dk), 5e-3, note=why))
        rows.append(Row(f'Table 5.6: {m * 1e3:.2f} g, Kve (s)', 'Table 5.6, p. 135', kve,
                        float(dv), 5e-3, note=why))
    worst = max(abs(sg / settling_pole(1.0) - 1) for sg in sigmas)
    rows.append(Row('Table 5.6: every row a double closed-loop pole at ln(50)/ts (Mp = 0, '
                    'ts = 1 s at 2 %) [largest deviation of the recovered pole]',
                    'p. 133', 'Mp = 0, ts = 1 s', f'{worst * 100:.3f} %',
                    status='reproduced' if worst < 1e-3 else 'differs',
                    note='' if worst < 1e-3 else 'the recovered poles spread'))
    setup = ('Setups.  Tables 5.1-5.5: a 1 rad/s ramp under the motor PD (a = 0.02 s), no '
             "strain noise, 1 s.  *flexarm setup*: the estimator's low-pass filter on "
             '(wf = 10 rad/s); Table 5.1 with the printed acceptance rule (window 40, '
             'σm = 1 g), Tables 5.2 and 5.4 with the relative rule (window 100, std < 15 % '
             'of the mean) and the beam correction m = m_e - m_b/4.  *thesis setup*: as the '
             'thesis states it (no filter, window 40, σm = 1 g; the beam correction kept).  '
             'Table 5.7: closed loop, a step of 1 rad, strain noise of variance 1e-5, the '
             'filter on; *flexarm setup* the relative rule, *thesis setup* the printed rule.  '
             'Tolerance 0.5 % of the printed estimate: half the smallest effect the tables '
             "show (Table 5.1's estimates lie 1.2-3.2 % under the payloads), so a row is "
             "reproduced only when flexarm reproduces the thesis' estimate, its bias "
             'included, not merely the payload (the thesis reports its estimator within '
             '4 %, p. 127: a band that wide passed a perfect estimator).  Figs. 5.1-5.3 '
             'and 5.9 are block diagrams (the estimator '
             'and the adaptive loop that flexarm_core/estimation.py and control/adaptive.py '
             'implement); Figs. 5.15-5.17 and Table 5.8 are measurements on the rig (rows '
             "`rig`, flexarm's simulation beside them).\n\n")
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for (t, mean, std), m in zip(traces, payloads):
        shown = std >= 0                          # after the window has filled
        axes[0].plot(t[shown], std[shown] * 1e3, label=f'{m * 1e3:.2f} g')
        axes[1].plot(t[shown], mean[shown] * 1e3, label=f'{m * 1e3:.2f} g')
    axes[0].axhline(1.0, color='k', lw=0.8, ls='--')
    axes[0].set_yscale('log')
    axes[0].set_ylabel('std of the window (g)')
    axes[1].set_ylabel('mean estimate (g)')
    axes[1].set_xlabel('t (s)')
    axes[0].set_title("Figs. 5.4-5.5: single-mass estimator, Table 5.1's runs, the thesis' "
                      'setup (no filter, 40 estimates, 1 g: dashed)', fontsize=9)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / 'ch5_estimates.png')
    plt.close(fig)
    worst = [float(np.max(np.abs(mean[t >= 0.4] / m - 1))) * 100
             for (t, mean, std), m in zip(traces, payloads)]
    rows.append(Row("Fig. 5.5: open loop, largest error of the window's mean estimate from "
                    '0.4 s to 1 s, 21.34 … 199.92 g (% of the payload) [thesis setup]',
                    'p. 127, Figs. 5.4-5.5', 'always below 4 %',
                    ' / '.join(f'{x:.3g}' for x in worst),
                    status='reproduced' if max(worst) < 4.0 else 'differs',
                    note=unless(max(worst) < 4.0, 'the mean leaves the 4 % band at the tip '
                                "acceleration's zero crossings (Fig. 5.6)")))
    rows += _ch5_acceptance_times(accepted_at, payloads)
    rows += _ch5_open_loop(out, runs, traces_2mode, payloads)
    rows += _ch5_pd_against_adaptive(out, payloads)
    return ('# Chapter 5\n\n' + setup + table(rows)
            + '\n![Figs. 5.4-5.5](ch5_estimates.png)\n'
            + '\n![Figs. 5.6-5.8](ch5_open_loop.png)\n'
            + '\n![Figs. 5.10-5.13](ch5_pd_adaptive.png)\n'
            + '\n![Fig. 5.14](ch5_closed_loop.png)\n')


def _ch5_open_loop_cause(note: str, converged: dict[float, float],
                         runs: dict[tuple[str, float], Any], payloads: list[float],
                         p: Any) -> str:
    """Tables 5.4-5.5: ``note`` with the measured part of the cause.

    Measured on the runs of the table: flexarm's window mean at the end of the run (1 s,
    ``converged``, kg per payload), and the single-mass estimator with a stiffness 10 % above
    the plant's (the converged estimate scales with c_e: m_e = G / (l^2 (theta_m - G/c_e)''),
    and G'' ~ -w0^2 G at the vibration).
    """
    from flexarm_core.estimation import EstimatorConfig, EstimatorModel

    def span(vals: list[float]) -> str:
        return f'{min(vals):+.1f} to {max(vals):+.1f} %'
    ours = [(converged[m] / m - 1) * 100 for m in payloads]
    stiff = EstimatorModel.single_mass(p.link.length, 1.1 * p.link.stiffness)
    cfg = EstimatorConfig(0.002, wf=10.0, beam_mass=p.link.mass)
    shifted = []
    for m in payloads:
        hist: list[Any] = []
        _estimate(runs['distributed', m], stiff, cfg, hist)
        shifted.append(((float(hist[0][1][-1]) - p.link.mass / 4) / m - 1) * 100)
    return (f"{note}.  Measured: flexarm's window mean converges to {span(ours)} of the "
            'payload by 1 s (the accepted values above are read earlier, during the '
            "filter's transient); the single-mass estimator with c_e = 1.1 c converges to "
            f"{span(shifted)}: the thesis' bias, common to both estimators, is what an "
            "estimator stiffness about 10 % above the plant's gives.  Ruled out by the "
            'experiments of ../chapter5.md: the filter cut-off, the small-denominator skip, '
            'the modal truncation, the beam correction.  Its cause in the thesis is not '
            'identified')


FIG_5_4_TIMES = (0.200, 0.250, 0.284, 0.316, 0.334)     # t_test printed in Fig. 5.4 (s)
FIG_5_7_TIMES = (0.330, 0.452, 0.524, 0.592, 0.638)     # t_test printed in Fig. 5.7 (s)


def _ch5_acceptance_times(accepted_at: dict[tuple[str, str, float], float],
                          payloads: list[float]) -> list[Row]:
    """The acceptance times Figs. 5.4 and 5.7 print, beside the runs of Tables 5.1 and 5.4.

    Tolerance: one sample (2 ms) on the time, what a run determines it to (the printed
    times have three decimals); one window of estimates (0.08 s, 24 % of the first printed
    time) was wider than the differences it judged.
    """
    rows = []
    figs = (('5.4', '5.1', 'single-mass plant', FIG_5_4_TIMES, 'p. 128'),
            ('5.7', '5.4', '2-mode plant', FIG_5_7_TIMES, 'p. 132'))
    for fig, table_no, label, times, page in figs:
        for setup in ('flexarm setup', 'thesis setup'):
            for m, printed in zip(payloads, times):
                t_acc = accepted_at[table_no, setup, m]
                name = (f'Fig. {fig} ({label}, single-mass estimator), {setup}: '
                        f'{m * 1e3:.2f} g, time the estimate is accepted (s)')
                if not np.isfinite(t_acc):
                    rows.append(Row(name, f'Fig. {fig}, {page}', printed,
                                    'never accepted in 1 s', status='differs',
                                    note=f'as in Table {table_no}: no filter, printed rule'))
                    continue
                early = (f'flexarm accepts at the first full window ({t_acc:.3f} s): its '
                         'noise-free estimate is exact on the model the estimator is built '
                         "from, so the window's std is under 1 g at once; the printed times, "
                         'growing with the payload, and the 1.2-3.2 % bias of Table 5.1 need '
                         "an error of the thesis' discrete estimator that decays; not "
                         'identified') if table_no == '5.1' else (
                         'earlier than printed and growing with the payload as printed; the '
                         "filter's transient (wf = 10 rad/s) and the relative rule set the "
                         "time here, the thesis' setup never accepts (row below)")
                rows.append(Row(name, f'Fig. {fig}, {page}', printed, t_acc, 0.002 / printed,
                                note=early))
    return rows


def _ch5_open_loop(out: Path, runs: dict[tuple[str, float], Any], traces_2mode: list[Any],
                   payloads: list[float]) -> list[Row]:
    """Figs. 5.6-5.8: the open-loop run and where the estimation fails; the 2-mode traces.

    Fig. 5.6 (p. 130): the arm under the motor PD and its tip acceleration; the thesis
    places the instants where the estimate "seems not to work" (Fig. 5.4) at the zero
    crossings of the tip acceleration.  flexarm: the window std of the thesis' setup
    (no filter, 40 estimates) on Table 5.1's 60.82 g run, its peaks against the crossings.
    Figs. 5.7-5.8: the window std and mean of Table 5.4's runs, flexarm's setup.
    """
    from flexarm_core.estimation import EstimatorConfig, EstimatorModel
    from flexarm_core.platforms import load_platform
    from scipy.signal import find_peaks
    p = load_platform('carbon_fibre')
    m = 0.06082
    res = runs['single_mass', m]
    t, tip = res.t, res.theta_t[0]
    acc = np.gradient(res.outputs['omega_t'][0], t)
    late = t > 0.1                                   # past the start of the ramp
    cross = np.nonzero(late[1:] & (np.sign(acc[1:]) != np.sign(acc[:-1])))[0] + 1
    hist: list[Any] = []
    _estimate(res, EstimatorModel.single_mass(p.link.length, p.link.stiffness),
              EstimatorConfig(0.002, wf=None, rule='printed', window=40), hist)
    _, _, std = hist[0]
    peaks = find_peaks(np.where(std > 0, std, 0.0))[0]
    peaks = peaks[t[peaks] > 0.2]                    # past the first full windows
    top = peaks[np.argsort(std[peaks])[-len(cross):]] if len(cross) else peaks[:0]
    lag = sorted(float(t[k] - t[cross[np.argmin(np.abs(t[cross] - t[k]))]]) for k in top)
    window = 40 * 0.002
    placed = len(lag) == len(cross) > 0 and all(0.0 <= x <= window for x in lag)
    size = float(np.max(std[top])) if len(top) else float('nan')
    rows = [Row('Figs. 5.4, 5.6: where the estimation fails, open loop, 60.82 g [largest '
                f'window std at those instants {size:.2g} kg]', 'p. 127-128, Fig. 5.6',
                'at the zero crossings of the tip acceleration (periodic)',
                'the largest peaks of the window std sit ' + ', '.join(f'{x:.3f}' for x in lag)
                + ' s after the crossings at ' + ', '.join(f'{t[k]:.3f}' for k in cross)
                + ' s (within one window of estimates, 0.080 s)',
                status='differs',
                note=('the instants reproduce, the failure does not: the peaks are round-off '
                      f'({size:.1g} kg against σm = 1e-3): numerator and denominator share '
                      'one difference stencil at one sample, so on the exact model the ratio '
                      'stays exact as the denominator crosses zero; a visible failure needs '
                      'an error the two do not share (model error: Figs. 5.7-5.8)')
                if placed else 'the window std does not peak at the crossings')]
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(8, 11))
    axes[0].plot(t, res.reference[:, 0], 'k--', lw=1, label='reference')
    axes[0].plot(t, res.theta_m[0], label='motor angle')
    axes[0].plot(t, tip, label='tip angle')
    axes[0].set_ylabel('angle (rad)')
    axes[0].set_title("Fig. 5.6 (a): open loop, 60.82 g, Tables 5.1-5.5's ramp", fontsize=9)
    axes[1].plot(t[1:-1], acc[1:-1])           # (np.gradient's one-sided ends left out)
    for k in cross:
        axes[1].axvline(t[k], color='0.6', lw=0.8, ls=':')
    axes[1].set_ylabel('tip acceleration (rad/s²)')
    axes[1].set_title('Fig. 5.6 (b): tip acceleration (dotted: its zero crossings)', fontsize=9)
    for (tt, mean, sd), mm in zip(traces_2mode, payloads):
        shown = sd >= 0
        axes[2].plot(tt[shown], sd[shown], label=f'{mm * 1e3:.2f} g')
        axes[3].plot(tt[shown], mean[shown], label=f'{mm * 1e3:.2f} g')
        axes[3].axhline(mm, color='0.6', lw=0.6)
    axes[2].set_yscale('log')
    axes[2].set_ylabel('std of the window (kg)')
    axes[2].set_title("Fig. 5.7: 2-mode plant, single-mass estimator, flexarm's setup "
                      '(accepted when std < 15 % of the mean)', fontsize=9)
    axes[3].set_ylabel('mean estimate (kg)')
    axes[3].set_title('Fig. 5.8: the window mean (grey: the payloads)', fontsize=9)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.set_xlabel('t (s)')
    axes[0].legend(fontsize=7)
    axes[3].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / 'ch5_open_loop.png')
    plt.close(fig)
    return rows


def _ch5_closed_loop_times(out: Path, closed: tuple[Any, Any, Any], pl: Any,
                           payloads: list[float]) -> list[Row]:
    """Fig. 5.14 and p. 135: the estimation in closed loop (Table 5.7's runs, flexarm setup).

    The time each run accepts its estimate (the first sample its accepted payload is set),
    the median over the seeds per payload; the figure, as Fig. 5.14, the window's mean
    estimate of the first seed of each payload over the first 2 s, the accepted value dashed.
    """
    t, accepted, mean = closed
    done = np.isfinite(accepted)
    when = np.where(done.any(axis=1), t[np.argmax(done, axis=1)], np.nan)
    medians = [float(np.nanmedian(when[pl == m])) for m in payloads]
    # "around 0.5 s" read as within a factor 1.5, as chapter 6's "around 0.012"
    ok = all(1 / 3 <= x <= 0.75 for x in medians)
    plt = pyplot()
    fig, axes = plt.subplots(len(payloads), 1, figsize=(8, 9), sharex=True)
    shown = t <= 2.0
    for ax, m in zip(axes, payloads):
        i = int(np.nonzero(pl == m)[0][0])
        est = np.where(mean[i] >= 0, mean[i], np.nan)      # -2 kg until the window is full
        ax.plot(t[shown], est[shown], label='mean of the last estimates')
        ax.plot(t[shown], accepted[i][shown], 'k--', label='accepted payload')
        ax.axhline(m, color='0.6', lw=0.8)
        ax.set_ylim(0.0, 1.6 * m)
        ax.set_ylabel(f'{m * 1e3:.2f} g\n(kg)', fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[0].set_title("Fig. 5.14: the estimation in closed loop (Table 5.7's runs, flexarm "
                      'setup, first seed)', fontsize=9)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    save_figure(fig, out / 'ch5_closed_loop.png')
    plt.close(fig)
    final = np.array([float(np.nanmedian(accepted[pl == m, -1])) for m in payloads])
    worst = float(np.max(np.abs(final / np.asarray(payloads) - 1)) * 100)
    rig = ("measured on the thesis' rig (p. 139); beside it flexarm's simulation of the same "
           'closed loop (Table 5.7, flexarm setup: gauge noise, no spillover)')
    return [
        Row('Fig. 5.14: estimation time in closed loop, median over the seeds at 21.34 / '
            '60.82 / 99.82 / 150.23 / 199.92 g (s) [flexarm setup]', 'p. 135, Fig. 5.14',
            'around 0.5 s, as in open loop (0.33-0.75)',
            ' / '.join(f'{x:.3g}' for x in medians), status='reproduced' if ok else 'differs',
            note=unless(ok, "accepted earlier: flexarm's rule (window 100, std < 15 % of "
                        "the mean) is not the thesis'; the thesis' own rule never accepts "
                        'under this noise (the Table 5.7 rows); which rule gives 0.5 s is '
                        'not measured')),
        Row('Fig. 5.17 (experiments): estimation time at 21.34 g (s)', 'p. 139, Fig. 5.17',
            0.41, medians[0], 0.002 / 0.41, note=rig, kind='rig'),
        Row('Fig. 5.17 (experiments): estimation time at 199.92 g (s)', 'p. 139, Fig. 5.17',
            0.89, medians[-1], 0.002 / 0.89, note=rig, kind='rig'),
        Row('Fig. 5.17 (experiments): largest estimation error over 21.34-199.92 g (%)',
            'p. 139, Fig. 5.17', '< 11', round(worst, 2), below=11.0, note=rig, kind='rig'),
    ]


def _ch5_pd_against_adaptive(out: Path, payloads: list[float]) -> list[Row]:
    """Figs. 5.10-5.13: the nominal PD (Table 5.6 at 60.82 g) and the adaptive PD, 21-200 g.

    The closed loop of Table 5.7 (a step of 1 rad, strain noise of variance 1e-5, one seed,
    the estimator's filter on and the relative acceptance rule for the adaptive PD).
    """
    runs = _ch5_pd_runs(payloads, {'strain_variance': 1e-5, 'seed': 11})
    rows: list[Row] = []
    (_, met_pd), (_, met_ad) = runs['nominal PD'], runs['adaptive PD']
    over_pd = np.asarray(met_pd['overshoot']) * 100
    over_ad = np.asarray(met_ad['overshoot']) * 100
    ts_pd = np.asarray(met_pd['settling_time'])
    ts_ad = np.asarray(met_ad['settling_time'])
    rows.append(Row(f'Fig. 5.10: nominal PD, overshoot at {payloads[-1] * 1e3:.2f} g (%)',
                    'p. 134, Fig. 5.10', 14.0, round(float(over_pd[-1]), 2), 0.5 / 14.0,
                    note=unless(abs(over_pd[-1] - 14.0) <= 0.5, 'the reconstructed '
                                f"loop overshoots {'more' if over_pd[-1] > 14 else 'less'} "
                                'than the thesis says')))
    heavier = bool(np.all(np.diff(over_pd) >= 0))
    rows.append(Row('Fig. 5.15 (experiments): nominal PD, overshoot over 21.34-199.92 g (%)',
                    'p. 138, Fig. 5.15', 'bigger overshoots for the heavier masses',
                    ' / '.join(f'{v:.3g}' for v in over_pd), status='rig',
                    note="measured on the thesis' rig; flexarm's simulation of the same loop "
                         + ('grows with the payload too' if heavier else
                            'does not grow monotonically with the payload')
                         + "; the rig's second-mode spillover at 21.34 g (p. 138) is outside "
                           'the single-mass model (compare.md: the distributed beam)',
                    kind='rig'))
    improved = bool(np.max(over_ad) < 0.5 * np.max(over_pd))
    rows.append(Row('Fig. 5.16 (experiments): adaptive PD, overshoot over 21.34-199.92 g (%) '
                    '[nominal PD: largest]', 'p. 139, Fig. 5.16, p. 141',
                    "the PD's efficiency vastly improved by the adaptive PD (against Fig. "
                    '5.15), supported by the simulations',
                    ' / '.join(f'{v:.3g}' for v in over_ad)
                    + f' [{float(np.max(over_pd)):.3g}]', status='rig',
                    note="measured on the thesis' rig (the figure prints no figure of merit: "
                         "the claim is p. 141's); flexarm's simulation of the same loop "
                         + ('overshoots less than half the nominal PD at its worst' if improved
                            else 'does not halve the worst overshoot of the nominal PD'),
                    kind='rig'))
    slower = bool(ts_pd[0] > ts_pd[1])
    rows.append(Row(f'Fig. 5.10: nominal PD, settling at {payloads[0] * 1e3:.2f} g / '
                    f'{payloads[1] * 1e3:.2f} g (s)', 'p. 134, Fig. 5.10',
                    'the lightest mass slightly slower than the nominal',
                    f'{ts_pd[0]:.3g} / {ts_pd[1]:.3g}',
                    status='reproduced' if slower else 'differs',
                    note='' if slower else 'the lightest mass settles first'))
    rows.append(Row(f'Fig. 5.12: adaptive PD, largest overshoot over {payloads[0] * 1e3:.4g}-'
                    f'{payloads[-1] * 1e3:.4g} g (%)', 'p. 135, Fig. 5.12',
                    'completely removed', round(float(np.max(over_ad)), 3), below=0.5,
                    note=unless(float(np.max(over_ad)) < 0.5, 'the adaptive PD overshoots '
                                'while the estimate is not yet accepted')))
    finite = ts_ad[np.isfinite(ts_ad)]
    spread = (float(np.ptp(finite) / np.mean(finite)) if len(finite) == len(ts_ad)
              else float('inf'))
    shorter = bool(np.all(ts_ad <= ts_pd + 1e-9))
    same = spread < 0.1
    why = []
    if not same:
        why.append(f'the settling time grows with the payload ({spread * 100:.0f} % spread, '
                   'over 10 %)')
    if not shorter:
        why.append("longer than the nominal PD's at "
                   + ', '.join(f'{m * 1e3:.2f} g' for m, a, b in zip(payloads, ts_ad, ts_pd)
                               if a > b + 1e-9))
    rows += _ch5_commands(payloads)
    rows.append(Row('Fig. 5.12: adaptive PD, settling over the payloads (s) [spread / mean]',
                    'p. 135, Fig. 5.12', 'reduced and nearly the same for every mass',
                    ', '.join(f'{x:.3g}' for x in ts_ad) + f' [{spread * 100:.1f} %]',
                    status='reproduced' if same and shorter else 'differs',
                    note='; '.join(why)))
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for col, (name, (res, _met)) in enumerate(runs.items()):
        for b, m in enumerate(payloads):
            axes[0, col].plot(res.t, res.theta_t[b], lw=1, label=f'{m * 1e3:.2f} g')
            axes[1, col].plot(res.t, res.command[b], lw=0.6)
        axes[0, col].plot(res.t, res.reference[:, 0], 'k--', lw=0.8)
        axes[0, col].set_title(f'{name}: tip angle (Figs. {"5.10" if col == 0 else "5.12"})',
                               fontsize=9)
        axes[1, col].set_title(f'{name}: command (Figs. {"5.11" if col == 0 else "5.13"})',
                               fontsize=9)
        axes[1, col].set_xlabel('t (s)')
    axes[0, 0].set_ylabel('θt (rad)')
    axes[1, 0].set_ylabel('V (V)')
    axes[0, 0].legend(fontsize=7)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / 'ch5_pd_adaptive.png')
    plt.close(fig)
    return rows


def _ch5_pd_runs(payloads: list[float], noise: dict[str, Any] | None) -> dict[str, Any]:
    """The nominal and the adaptive PD on Table 5.7's step of 1 rad, every payload once.

    The nominal PD has Table 5.6's gains at 60.82 g.  Returns name -> (result, metrics);
    ``noise`` is the scenario's noise mapping (None: no noise).
    """
    from flexarm_core.scenario import scenario_from_dict
    runs = {}
    for name, ctrl in (('nominal PD', {'type': 'pid', 'kp': -0.7963, 'kv': 0.07447,
                                       'tau': 0.05}),
                       ('adaptive PD', {'type': 'adaptive', 'tau': 0.05,
                                        'estimator': {'model': 'single_mass', 'wf': 10.0}})):
        spec = dict(platform='carbon_fibre', km='thesis', payload=0.06082, payloads=payloads,
                    batch=1, model={'type': 'single_mass'}, sample_time=0.002, duration=4.0,
                    v_max=20.0, reference=dict(type='step', target=1.0),
                    controller=dict(ctrl, a=0.02, compensate_coupling=True))
        if noise is not None:
            spec['noise'] = noise
        runs[name] = scenario_from_dict(spec).run()
    return runs


def _ch5_commands(payloads: list[float]) -> list[Row]:
    """Figs. 5.11 and 5.13: the command of the nominal and the adaptive PD over 21-200 g.

    The runs of Figs. 5.10-5.12 without the gauge noise (the thesis' signals are noisy, and
    a noise draw would decide a peak): the command's range, and for the nominal PD the
    time of its slow hump (the largest value after 0.1 s of a 50 ms moving average), the
    feature the text calls "slightly delayed in time for the bigger masses".  The plot
    ranges are read from the figures' y axes (Fig. 5.11: -0.1 … 0.25 V, Fig. 5.13:
    -0.5 … 1 V over 0-10 s).
    """
    cmd = {name: (res.t, np.asarray(res.command))
           for name, (res, _) in _ch5_pd_runs(payloads, None).items()}
    t, v = cmd['nominal PD']
    late = t >= 0.1
    smooth = np.array([np.convolve(row, np.ones(25) / 25, 'same') for row in v])
    hump = [float(t[np.argmax(np.where(late, row, -np.inf))]) for row in smooth]
    later = bool(np.all(np.diff(hump) > 0))
    grams = ' / '.join(f'{m * 1e3:.2f}' for m in payloads)
    rows = [Row(f"Fig. 5.11: nominal PD, time of the command's hump after 0.1 s at {grams} g "
                '(s) [noise-free]', 'p. 134, Fig. 5.11',
                'very similar for all masses, slightly delayed in time for the bigger masses',
                ' / '.join(f'{x:.3g}' for x in hump),
                status='reproduced' if later else 'differs',
                note=unless(later, 'the hump does not come later for every heavier mass'))]
    for name, fig, lo, hi in (('nominal PD', '5.11', -0.1, 0.25),
                              ('adaptive PD', '5.13', -0.5, 1.0)):
        t, v = cmd[name]
        late = t >= 0.1
        inside = bool(v.min() >= lo and v.max() <= hi)
        k = np.unravel_index(np.argmax(v), v.shape)
        rows.append(Row(
            f'Fig. {fig}: {name}, range of the command over the payloads (V) [noise-free; '
            'after 0.1 s]', f'p. 134-137, Fig. {fig}',
            f"{lo:g} … {hi:g} (the plot's y axis)",
            f'{v.min():.3g} … {v.max():.3g} [{v[:, late].min():.3g} … '
            f'{v[:, late].max():.3g}]', status='reproduced' if inside else 'differs',
            note=unless(inside,
                        f'the largest command is {v[k]:.3g} V at {payloads[k[0]] * 1e3:.2f} g, '
                        f't = {t[k[1]]:.3g} s: '
                        + ("the 1 rad step of Table 5.7's runs meets the PD on its first "
                            'sample' if t[k[1]] < 0.1 else
                            "the gains switch to the accepted estimate's there (the thesis' "
                            'switch has no bumpless transfer)')
                        + "; outside the plot's axis, and the thesis does not say which "
                          'reference or signal its plot shows: cause not found')))
    return rows
