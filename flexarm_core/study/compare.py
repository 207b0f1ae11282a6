"""The comparison study as a Markdown page and figures (``flexarm compare``).

Writes ``<out>/compare.md``, ``<out>/compare_responses.png`` and
``<out>/compare_residual.png`` from :func:`flexarm_core.study.peers.run_study` (deterministic:
fixed noise seeds, so the page regenerates byte for byte).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flexarm_core.plotting import pyplot, save_figure
from flexarm_core.study.peers import (DEFINITIONS, DISTRIBUTED, DISTRIBUTED_CONTROLLERS,
                                      GLASS_CONTROLLERS, GLASS_NOMINAL, GLASS_PAYLOADS, METRICS,
                                      NOMINAL, Q_INTEGRAL, run_study, SI_BAND, STRAIN_VARIANCE,
                                      StudyResult, UNITS)

GLASS_DURATION = 6.0
"""s: the glass arm's runs (its mode, 3.3 rad/s, is half the carbon arm's)."""

LABELS = {'settling_time': 'settling (2 %)', 'overshoot': 'overshoot',
          'residual_vibration': 'residual after its move',
          'residual_after_1s': 'residual 1 s after its move', 'peak_voltage': 'peak command',
          'energy': 'energy', 'command_noise': 'command noise (> 20 Hz)'}


def _fmt(key: str, v: float) -> str:
    if not np.isfinite(v):
        return 'never'
    if key == 'overshoot':
        return f'{v * 100:.2f}'
    return f'{v:.3g}'


def _table(r: StudyResult, pick: Any) -> list[str]:
    head = '| controller | family | ' + ' | '.join(
        f'{LABELS[k]} ({UNITS[k]})' for k in METRICS) + ' |'
    lines = [head, '|---|---|' + '---|' * len(METRICS)]
    for name in r.metrics:
        lines.append(f'| {name} | {r.families[name]} | '
                     + ' | '.join(_fmt(k, pick(name, k)) for k in METRICS) + ' |')
    return lines


def _range(r: StudyResult) -> str:
    return f'{min(r.payloads) * 1e3:.4g}-{max(r.payloads) * 1e3:.4g} g'


def _verdicts(r: StudyResult) -> list[str]:
    """Plain statements: the best thesis controller against the best peer, per metric."""
    out = []
    for label, pick in (('at the nominal payload', r.at),
                        (f'worst case over {_range(r)}', r.worst)):
        for k in ('settling_time', 'residual_after_1s', 'overshoot', 'peak_voltage',
                  'command_noise'):
            best = {}
            for fam in ('thesis', 'peer'):
                names = [n for n in r.metrics if r.families[n] == fam]
                vals = {n: pick(n, k) for n in names}
                n = min(vals, key=lambda x: (vals[x], x))
                best[fam] = (n, vals[n])
            (tn, tv), (pn, pv) = best['thesis'], best['peer']
            if tv < pv:
                who = f"the thesis' **{tn}** ({_fmt(k, tv)}) beats the best peer, {pn} " \
                      f'({_fmt(k, pv)})'
            elif pv < tv:
                who = f'the peer **{pn}** ({_fmt(k, pv)}) beats the best thesis controller, ' \
                      f'{tn} ({_fmt(k, tv)})'
            else:
                who = f'{tn} and {pn} tie ({_fmt(k, tv)})'
            out.append(f'* {LABELS[k]} ({UNITS[k]}), {label}: {who}.')
    return out


def _durations(r: StudyResult) -> list[str]:
    """The shapers' durations: how long after the reference's end their moves end."""
    shaped = [f'{n} {d:.3g} s' for n, d in r.move_delay.items() if d > 0]
    return ["* The shapers' durations (their moves end this long after the reference's): "
            f"{', '.join(shaped)}."] if shaped else []


def _definitions(r: StudyResult) -> list[str]:
    """How each column is measured, the noise model, and each shaper's own move."""
    std = np.sqrt(STRAIN_VARIANCE)
    lines = [f'* **{LABELS[k]}** ({UNITS[k]}): {DEFINITIONS[k]}.' for k in METRICS]
    lines += _durations(r)
    lines.append(
        f'* Noise: the gauge reads the coupling torque plus white noise of variance '
        f'{STRAIN_VARIANCE:g} N² m² (std {std:.3g} N m, one draw per 2 ms sample, '
        "Table 5.7's), the encoder quantises the motor angle at the platform's resolution; "
        "the LQR's Kalman filter is matched to that gauge noise (`gauge_std` "
        f'{std:.3g} N m).')
    return lines


def _saturation(r: StudyResult) -> list[str]:
    """What saturates the controllers at the rig's limit: the move or the gauge noise."""
    out = []
    for name, quiet in r.noise_free.items():
        noisy_peak, noise = r.at(name, 'peak_voltage'), r.at(name, 'command_noise')
        if quiet['peak_voltage'] < 0.99 * noisy_peak:
            cause = 'the gauge noise, not the move, drives it into the limit'
        elif quiet['command_noise'] > 0.1 * quiet['peak_voltage']:
            cause = 'not the noise: the loop oscillates above 20 Hz on its own'
        else:
            cause = 'the move itself reaches the limit'
        out.append(f'* **{name}** reaches {noisy_peak:.3g} V at {r.nominal * 1e3:.2f} g with '
                   f'{noise:.3g} V RMS of command noise above 20 Hz; the same run without '
                   f"gauge noise peaks at {quiet['peak_voltage']:.3g} V with "
                   f"{quiet['command_noise']:.3g} V of it: {cause}.")
    return out


DELAY_SLACK = 1.1
"""A controller tolerates the delay when its residual 1 s after its move stays under
1 % of the move or within this factor of its residual without the delay."""


def _tolerates(r: StudyResult, d: StudyResult, name: str) -> bool:
    with_d, without = d.at(name, 'residual_after_1s'), r.at(name, 'residual_after_1s')
    return bool(with_d < 0.01 or with_d <= DELAY_SLACK * without)


def _delay_table(r: StudyResult, d: StudyResult) -> list[str]:
    keys = ('settling_time', 'overshoot', 'residual_after_1s', 'command_noise')
    lines = ['| controller | family | ' + ' | '.join(f'{LABELS[k]} ({UNITS[k]})' for k in keys)
             + ' | residual 1 s after without the delay (rad) | tolerates it |',
             '|---|---|' + '---|' * (len(keys) + 2)]
    for name in d.metrics:
        without = r.at(name, 'residual_after_1s')
        lines.append(f'| {name} | {d.families[name]} | '
                     + ' | '.join(_fmt(k, d.at(name, k)) for k in keys)
                     + f" | {_fmt('residual_after_1s', without)} | "
                     + ('yes' if _tolerates(r, d, name) else 'no') + ' |')
    return lines


def write_report(r: StudyResult, out: Path, delayed: StudyResult | None = None,
                 glass: StudyResult | None = None,
                 distributed: StudyResult | None = None) -> str:
    """The Markdown page (and its two figures in ``out``).

    ``delayed``: the carbon study at the nominal payload with one extra sample of command
    delay; ``glass``: the study of the glass-fibre arm; ``distributed``: the carbon study on
    the distributed beam (two modes).
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 5))
    for name, (t, th) in r.responses.items():
        ax.plot(t, th, lw=1, label=name)
    ax.plot(t, r.reference, 'k--', lw=1, label='reference')
    ax.set_xlabel('t (s)')
    ax.set_ylabel('tip angle (rad)')
    ax.set_title(f'1 rad in 1 s at {NOMINAL * 1e3:.2f} g (first seed)', fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, out / 'compare_responses.png')
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(9, 5))
    grams = np.array(r.payloads) * 1e3
    for name in r.metrics:
        v = np.mean(r.metrics[name]['residual_after_1s'], axis=1)
        ax.semilogy(grams, np.maximum(v, 1e-6), 'o-' if r.families[name] == 'peer' else 's--',
                    lw=1, label=name)
    ax.axvline(NOMINAL * 1e3, color='k', lw=0.8, ls=':')
    ax.axhline(0.01, color='k', lw=0.8, ls='--')
    ax.set_xlabel('payload (g); designed at 60.82 g (dotted)')
    ax.set_ylabel('residual vibration 1 s after its move (rad)')
    ax.set_title('Sensitivity to the payload: every controller (dashed: 1 % of the move)',
                 fontsize=9)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, out / 'compare_residual.png')
    plt.close(fig)
    grams_txt = ', '.join(f'{g:g}' for g in grams)
    lines = [
        "# The thesis' controllers against input shaping and LQR", '',
        'Generated by `flexarm compare` (do not edit: regenerate; '
        '`flexarm_core/study/peers.py`).  '
        'Carbon-fibre arm, single-mass model, 1 rad in 1 s on the (9, 1600) trajectory, 2 ms '
        "digital loops, the rig's ±2 V, gauge noise of the thesis (strain variance 1e-5 "
        f'N² m²), {r.seeds} noise seeds per payload, payloads {grams_txt} g.  Every '
        'controller designed at 60.82 g: open-loop system inversion (chapter 3), PD with '
        "Table 5.6's 60.82 g gains (chapter 5), robust (chapter 4, the carbon scenario's "
        'gains), adaptive PD (chapter 5), force waves (chapter 6); the peers: ZV/ZVD/EI input '
        'shaping of the reference on the motor PD, the specified-insensitivity (SI) shaper '
        f'holding 5 % over ±{SI_BAND / 2:g} of the design mode, LQR on a Kalman estimate, and '
        f'the servo LQR (integral action on the measured tip error, weight {Q_INTEGRAL:g}).  '
        'Means over the seeds; "never": not within 2 % by the end of the 4 s run.', '',
        '## How each column is measured', '',
        *_definitions(r), '',
        '## At the nominal payload (60.82 g)', '',
        *_table(r, r.at), '',
        *(['Saturation at the nominal payload:', '', *_saturation(r), '']
          if r.noise_free else []),
        f'## Worst case over {_range(r)}', '',
        *_table(r, r.worst), '',
        '## Stated plainly', '',
        *_verdicts(r), '',
        'The single-mass model has no structural damping: a controller that does not damp '
        'the beam actively (open-loop inversion, input shaping) leaves the ringing of any '
        'payload it was not designed for, which the residual-versus-payload figure shows '
        '(the input-shaping sensitivity curve: ZVD and EI wider than ZV).', '',
        '![responses](compare_responses.png)', '',
        '![residual vibration versus payload](compare_residual.png)', '']
    if delayed is not None:
        tol = [n for n in delayed.metrics if _tolerates(r, delayed, n)]
        lines += [
            '## One extra sample of command delay (the cross-process realtime case)', '',
            'Across processes in real time the command for sample k reaches the plant during '
            'sample k, which applies it from sample k + 1: one sample (2 ms) more than the '
            'lockstep graph and the tables above.  The same runs at '
            f'{delayed.nominal * 1e3:.2f} g with `command_delay: 1` (deterministic, so this '
            "page regenerates; a realtime run adds the machine's own jitter on top).  "
            '"Tolerates it": residual 1 s after its move under 1 % of the move, or '
            f'within {DELAY_SLACK:g}x of the figure without the delay.', '',
            *_delay_table(r, delayed), '',
            f'{len(tol)} of {len(delayed.metrics)} controllers tolerate it'
            + (f': {", ".join(tol)}.' if tol else '.')
            + '  One sample of delay alone does not explain the realtime instability once '
            'seen with the robust controller across processes (docs/safety.md): that run had '
            'stalls of tens of milliseconds on top.', '']
    if distributed is not None:
        lines += [
            f'## The distributed beam ({_range(distributed)})', '',
            'The same study on the distributed-parameter model of the carbon beam (chapter 2, '
            'its first two modes), so the second mode is in the plant; beside the same '
            'controllers, the two-mode shaper: one ZVD per closed-loop mode of that model, '
            'convolved.  Every controller still designed as above (the single-mass model, '
            'bar the two-mode shaper).', '',
            *_durations(distributed), '',
            '### At the nominal payload', '',
            *_table(distributed, distributed.at), '',
            *([*_saturation(distributed), ''] if distributed.noise_free else []),
            f'### Worst case over {_range(distributed)}', '',
            *_table(distributed, distributed.worst), '',
            '### Stated plainly', '',
            *_verdicts(distributed), '']
    if glass is not None:
        lines += [
            f'## Glass-fibre arm ({_range(glass)})', '',
            'The same manoeuvre and noise on the glass-fibre arm (Table 2.6, its platform '
            f'file), {GLASS_DURATION:g} s runs, every controller designed at '
            f'{glass.nominal * 1e3:.2f} g: the ones whose design follows from the platform '
            "(the PD of Table 5.6, the adaptive PD's table and the robust gains are the "
            "carbon rig's).", '',
            *_durations(glass), '',
            '### At the nominal payload', '',
            *_table(glass, glass.at), '',
            *([*_saturation(glass), ''] if glass.noise_free else []),
            f'### Worst case over {_range(glass)}', '',
            *_table(glass, glass.worst), '',
            '### Stated plainly', '',
            *_verdicts(glass), '']
    return '\n'.join(lines)


def write_page(out: Path, seeds: int = 3, scheduler: str | None = None) -> Path:
    """Run the study and write ``out/compare.md`` and its figures; returns the page's path.

    ``seeds`` noise seeds per payload; on the dask ``scheduler`` or in-process.
    """
    out.mkdir(parents=True, exist_ok=True)
    r = run_study(seeds=seeds, scheduler=scheduler)
    delayed = run_study(payloads=(NOMINAL,), seeds=seeds, scheduler=scheduler,
                        command_delay=1)
    glass = run_study(GLASS_CONTROLLERS, payloads=GLASS_PAYLOADS, seeds=seeds,
                      scheduler=scheduler, platform='glass_fibre', nominal=GLASS_NOMINAL,
                      duration=GLASS_DURATION)
    dist = run_study(DISTRIBUTED_CONTROLLERS, seeds=seeds, scheduler=scheduler,
                     model=DISTRIBUTED)
    page = out / 'compare.md'
    page.write_text(write_report(r, out, delayed, glass, dist))
    return page
