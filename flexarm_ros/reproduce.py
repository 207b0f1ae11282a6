"""``flexarm reproduce``: the thesis' tables and figures from flexarm_core.

Writes ``<out>/chapterN.md`` and PNG figures for chapters 3 to 6, and ``<out>/README.md``
with the counts of each status per chapter.  Every table row is a :class:`Row`: the value
the thesis prints (with where), flexarm's value, the relative difference, and a status
(:data:`STATUS_MEANING`):

* ``reproduced``: within the tolerance stated in the row (or inside the printed bound),
  computed from the thesis' printed inputs;
* ``consistent``: within it, but the value is data flexarm holds (a transcription in a
  platform file) or was used to fit a parameter: shown, not counted as reproduced;
* ``differs``: outside it, with the measured cause in the note (or what was tried);
* ``rig``: a measurement on the thesis' rig, flexarm's simulation of the same experiment
  beside it: never counted as reproduced;
* ``not reproducible``: the printed value cannot follow from the printed inputs, with the
  evidence (the computation from the printed numbers, or the erratum) in the note.

Values without a printed counterpart are listed under the table, never in it.  Everything
is computed here from the core (no ROS); the output is deterministic (fixed seeds).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path
import re
from typing import Any, Callable

import numpy as np

STATUSES = ('reproduced', 'consistent', 'differs', 'rig', 'not reproducible')
STATUS_MEANING = {
    'reproduced': "flexarm's value, computed from the thesis' printed inputs, lies within the "
                  "printed precision or the method's stated error of the printed value (the "
                  'tolerance is in the row)',
    'consistent': 'within the tolerance, but the value is data flexarm holds (a platform '
                  'file transcribes it) or was used to fit a parameter: shown, not counted '
                  'as reproduced',
    'differs': 'outside the tolerance, with the measured cause in the note, or "cause not '
               'found" and what was tried',
    'rig': "a measurement on the thesis' rig; flexarm's simulation of the same experiment "
           'is beside it, never counted as reproduced',
    'not reproducible': 'the printed inputs cannot give the printed value, with the '
                        'evidence in the note',
}
"""What each status means (stated at the top of the summary page)."""
ATTRIBUTION = ('Reproduces results of Francisco Ramos de la Flor, *Vibration Control '
               'Strategies for a Very Lightweight One Degree-Of-Freedom Flexible Arm Built '
               'with Composite Material*, PhD thesis, Universidad de Castilla-La Mancha '
               '(UCLM), 2009, supervisor Vicente Feliu Batlle.  Printed values are quoted '
               "from the thesis with their page; the computations are flexarm's.")
"""The line every report page starts with."""
KINDS = ('', 'data', 'fit', 'rig')
"""What a row compares: '' a computation from printed inputs; 'data' a transcription
flexarm holds; 'fit' a value a parameter was fitted to; 'rig' a rig measurement."""


@dataclass(frozen=True)
class Row:
    """One printed value beside flexarm's.

    Attributes
    ----------
    quantity : str
        What is compared, with units.
    source : str
        Where the thesis prints it (table, equation, page).
    thesis : float or str
        The printed value (a number, or a printed bound/claim such as ``'< 1e-3'``).
    ours : float or str
        flexarm's value.
    tol : float, optional
        Relative tolerance for ``reproduced`` (numbers).
    below : float, optional
        ``reproduced`` when ``abs(ours) < below`` (printed bounds).
    status : str, optional
        Set when the status is not a numeric comparison (claims, evidence).
    note : str
        The cause or the evidence; required unless ``reproduced`` or ``consistent``.
    kind : str
        One of :data:`KINDS`: a row of ``data`` or ``fit`` within its tolerance is
        ``consistent``; a ``rig`` row is ``rig`` whatever the difference.
    """

    quantity: str
    source: str
    thesis: float | str
    ours: float | str
    tol: float | None = None
    below: float | None = None
    status: str | None = None
    note: str = ''
    kind: str = ''

    def verdict(self) -> str:
        """The row's status (raises ValueError naming the row if it cannot be given)."""
        if self.thesis in ('', '-', None) or not self.source:
            raise ValueError(f'row {self.quantity!r}: no printed thesis value or source')
        if self.status is not None:
            st = self.status
        elif self.below is not None and isinstance(self.ours, (int, float)):
            st = 'reproduced' if abs(self.ours) < self.below else 'differs'
        elif self.tol is not None and _num(self.thesis) and _num(self.ours):
            rel = abs(self.ours - self.thesis) / abs(self.thesis)
            st = 'reproduced' if rel <= self.tol else 'differs'
        else:
            raise ValueError(f'row {self.quantity!r}: no status, tolerance or bound')
        if self.kind not in KINDS:
            raise ValueError(f'row {self.quantity!r}: kind {self.kind!r} not one of {KINDS}')
        if self.kind == 'rig':
            st = 'rig'
        elif self.kind in ('data', 'fit') and st == 'reproduced':
            st = 'consistent'
        if st not in STATUSES:
            raise ValueError(f'row {self.quantity!r}: status {st!r} not one of {STATUSES}')
        if st not in ('reproduced', 'consistent') and not self.note:
            raise ValueError(f'row {self.quantity!r}: {st} without a cause or evidence')
        return st

    def criterion(self) -> str:
        """The tolerance or bound the status was judged by."""
        if self.tol is not None:
            return f'{self.tol * 100:g} %'
        if self.status is not None:
            return 'claim'
        if self.below is not None:
            return f'abs < {self.below:g}'


def _num(v: Any) -> bool:
    return isinstance(v, (int, float, np.floating)) and not isinstance(v, bool)


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return f'{float(v):.6g}'
    return str(v)


def table(rows: list[Row]) -> str:
    """Markdown table of the rows (every row must have a thesis value and a status)."""
    out = ['| quantity | thesis | source | flexarm | difference | tolerance | status | note |',
           '|---|---|---|---|---|---|---|---|']
    for r in rows:
        st = r.verdict()
        diff = ''
        if _num(r.thesis) and _num(r.ours) and r.thesis:
            diff = f'{(r.ours - r.thesis) / abs(r.thesis) * 100:+.2f} %'
        out.append(f'| {r.quantity} | {_fmt(r.thesis)} | {r.source} | {_fmt(r.ours)} | {diff} '
                   f'| {r.criterion()} | {st} | {r.note} |')
    return '\n'.join(out) + '\n'


def extras(items: list[tuple[str, Any]]) -> str:
    """flexarm's values that the thesis does not print (shown under the table)."""
    if not items:
        return ''
    return ('\nflexarm only (the thesis prints no value for these):\n\n'
            + ''.join(f'* {name}: {_fmt(v)}\n' for name, v in items))


def count_statuses(text: str) -> dict[str, int]:
    """Counts of each status in a generated chapter page."""
    counts = dict.fromkeys(STATUSES, 0)
    for line in text.splitlines():
        cells = [c.strip() for c in line.split('|')]
        if len(cells) == 10 and cells[7] in STATUSES:
            counts[cells[7]] += 1
    return counts


def summary(out: Path) -> str:
    """docs/results/README.md: the status counts of every chapter page in ``out``."""
    lines = ['# Thesis reproduction results', '', ATTRIBUTION, '',
             'Generated by `flexarm reproduce --out docs/results` (do not edit: regenerate). '
             "Each row puts the value the thesis prints beside flexarm's, with the tolerance "
             'it is judged by and a status; the note gives the measured cause of a '
             'difference or the evidence that the printed value cannot follow from the '
             'printed inputs.  The statuses:', '',
             *[f'* **{k}**: {v}.' for k, v in STATUS_MEANING.items()], '',
             '| chapter | rows | ' + ' | '.join(STATUSES) + ' |',
             '|---|---|' + '---|' * len(STATUSES)]
    total = dict.fromkeys(STATUSES, 0)
    for page in sorted(out.glob('chapter*.md'), key=lambda p: int(re.sub(r'\D', '', p.name))):
        c = count_statuses(page.read_text())
        total = {k: total[k] + c[k] for k in STATUSES}
        lines.append(f'| [{page.stem[7:]}]({page.name}) | {sum(c.values())} | '
                     + ' | '.join(str(c[k]) for k in STATUSES) + ' |')
    lines.append(f'| all | {sum(total.values())} | '
                 + ' | '.join(str(total[k]) for k in STATUSES) + ' |')
    lines += ['', 'The comparison with input shaping and LQR is [compare.md](compare.md) '
              '(`flexarm compare`).', '',
              'Why values differ (Km, the (3.26) limit, misprints in (2.46)-(2.52), (5.33), '
              'Table 6.1, the chapter 4 motor constants) is in ../chapter3.md to '
              '../chapter6.md and ../models.md; `benchmarks/bench_table_5_7.py` runs Table '
              "5.7 with the thesis' 2000 seeds.", '']
    return '\n'.join(lines)


def chapter2(out: Path) -> str:
    """Tables 2.1-2.6: the platform files against the printed data."""
    from flexarm_core.control.motor import gains_from_a, gains_from_budget
    from flexarm_core.platforms import load_platform
    dur, carbon, glass = (load_platform(n) for n in ('duraluminium', 'carbon_fibre',
                                                     'glass_fibre'))
    exact = 1e-9                 # data entry: the file must hold the printed number
    rows = [
        Row("Young's modulus E (Pa)", 'Table 2.1, p. 39', 6.89e10, dur.link.youngs_modulus,
            exact),
        Row('tensile yield strength σe (Pa)', 'Table 2.1, p. 39', 1.45e8,
            dur.link.yield_strength, exact),
        Row('cross-section inertia Iz (m⁴)', 'Table 2.2, p. 39', 1.858e-9, dur.link.iz, exact),
        Row('beam length l (m)', 'Table 2.2, p. 39', 0.87, dur.link.length, exact,
            note='the text (p. 38) says 0.89 m; the table is used'),
        Row('beam mass mb (kg)', 'Table 2.2, p. 39', 0.160, dur.link.mass, exact),
        Row('nominal payload inertia Jp (kg m²)', 'Table 2.2, p. 39', 2.95e-4,
            dur.payload.inertia, exact),
        Row('minimum payload (kg)', 'Table 2.2, p. 39', 0.96, dur.payload.min, exact),
        Row('nominal payload (kg)', 'Table 2.2, p. 39', 1.9, dur.payload.nominal, exact),
        Row('maximum payload (kg)', 'Table 2.2, p. 39', 3.06, dur.payload.max, exact),
        Row('motor inertia Jm (kg m², read link side)', 'Table 2.3, p. 39', 0.055,
            dur.actuator.j_link, exact,
            note='read as seen from the link (../platforms.md); chapter 4 needs other motor '
                 'constants (duraluminium_ch4, chapter 4 page)'),
        Row('viscous friction ν (N m s, read link side)', 'Table 2.3, p. 39', 56.05e-3,
            dur.actuator.nu_link, exact),
        Row('motor constant Km (N m/V)', 'Table 2.3, p. 39', 0.226, dur.actuator.km, exact),
        Row('reduction nr', 'Table 2.3, p. 39', 50.0, float(dur.actuator.nr), exact),
        Row('servo amplifier command range (V)', 'p. 39', 9.64, dur.actuator.v_max, exact),
    ]
    act = carbon.actuator
    g21 = gains_from_budget(act.jm, act.nu, act.km, act.nr, carbon.link.stiffness, 0.8, 0.2)
    g21a = gains_from_a(act.jm, act.nu, act.km, 0.02)
    rows += [
        Row('motor inertia Jm (kg m², motor side)', 'Table 2.4, p. 42', 6.873e-5, act.jm,
            exact),
        Row('viscous friction ν (N m s, motor side)', 'Table 2.4, p. 42', 1.041e-3, act.nu,
            exact),
        Row('motor constant Km (N m/V)', 'Table 2.4, p. 42', 0.21, act.km, exact),
        Row('Km behind the gains of chapters 3 and 5 (N m/V)', 'Table 2.4, p. 42', 0.21,
            act.km_thesis, exact, status='not reproducible',
            note=f'with Km = 0.21, (3.4) at a = 0.02 s gives Kpm = {g21a.kpm:.3f}, Kvm = '
                 f'{g21a.kvm:.4f} (printed 0.760, 0.0258, p. 126) and (3.14) Kvm = '
                 f'{g21.kvm:.4f}, a = {g21.a:.5f} (printed 0.0639, 0.00888, p. 65); Km = 0.226 '
                 'gives every printed gain of chapters 3 and 5 within 0.1 % (chapter 3 page), '
                 'so those chapters use 0.226'),
        Row('reduction nr', 'Table 2.4, p. 42', 50.0, float(act.nr), exact),
        Row("carbon link: Young's modulus (Pa)", 'Table 2.5, p. 45', 122.7e9,
            carbon.link.youngs_modulus, exact),
        Row('carbon link: Iz (m⁴)', 'Table 2.5, p. 45', 3.017e-12, carbon.link.iz, exact),
        Row('carbon link: length (m)', 'Table 2.5, p. 45', 0.7, carbon.link.length, exact),
        Row('carbon link: minimum payload (kg)', 'Table 2.5, p. 45', 0.02134,
            carbon.payload.min, exact),
        Row('carbon link: nominal payload (kg)', 'Table 2.5, p. 45', 0.06082,
            carbon.payload.nominal, exact),
        Row('carbon link: maximum payload (kg)', 'Table 2.5, p. 45', 0.19992,
            carbon.payload.max, exact),
        Row("glass link: Young's modulus (Pa)", 'Table 2.6, p. 45', 39e9,
            glass.link.youngs_modulus, exact),
        Row('glass link: Iz (m⁴)', 'Table 2.6, p. 45', 3.976e-12, glass.link.iz, exact),
        Row('glass link: length (m)', 'Table 2.6, p. 45', 1.0, glass.link.length, exact),
        Row('glass link: nominal payload (kg)', 'Table 2.6, p. 45', 0.04376,
            glass.payload.nominal, exact),
    ]
    nl = glass.nonlinear
    rows += [Row(f'glass link, nonlinear model (2.65): {k}', 'Table 2.6, p. 45', v,
                 getattr(nl, k), exact)
             for k, v in (('alpha', 8.7907), ('beta', 0.5139), ('xi', 0.0458),
                          ('gamma', 0.4462))]
    more = [('not used by flexarm: shear modulus G (Table 2.1)', '2.58e10 Pa'),
            ('not used: density ρV (Table 2.1)', '2.7 printed, evidently 2700 kg/m³'),
            ('beam masses the tables do not give (carbon, glass): from an assumed density',
             f'{carbon.link.mass * 1e3:.1f} g, {glass.link.mass * 1e3:.1f} g '
             '(../platforms.md)')]
    rows = [r if r.status is not None else replace(r, kind='data') for r in rows]
    return ('# Chapter 2\n\nThe platform files of config/platforms against the printed data '
            '(a data check, tolerance 1e-9: `consistent`, never counted as reproduced).  '
            'Where a chapter needs other values than its '
            'table, the row says so; the variant platforms are on the chapter pages.\n\n'
            + table(rows) + extras(more))


def _plt() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _save(fig: Any, path: Path) -> None:
    # no timestamp or version in the PNG: regenerated figures are byte-identical
    fig.savefig(path, dpi=100, metadata={'Software': None})


def chapter3(out: Path) -> str:
    """Gains (3.4)/(3.14), feasibility region (Fig. 3.7), selection rules, inversion."""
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
    plt = _plt()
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
    _save(fig, out / 'ch3_inversion.png')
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

    small = _small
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
    plt = _plt()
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
                            note=_unless(inside, why) + (
                                '' if m != 0.09982 else
                                ('; ' if not inside else '') + 'p. 66 names (8, 1000) "for '
                                'the 60 g payload"; Fig. 3.21 shows it on 99.82 g, the reading '
                                'used here (an interpretation)')))
    ax[0].set_title('Fig. 3.20: the inversion for 60.82 g on other payloads', fontsize=9)
    ax[1].set_title('Fig. 3.21: trajectories redesigned for the actual payloads', fontsize=9)
    _finish_tip_axes(fig, ax, out / 'ch3_payload.png', 7)
    return rows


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
    plt = _plt()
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
    _save(fig, out / 'ch4_payloads.png')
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
                    note=_unless(inside, ', '.join(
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
                    note=_unless(small, f'over the whole move it is {np.max(gap):.3g} rad: '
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
                    note=_unless(ok, 'the robust loop overshoots more than 1 %')))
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
                    note=_unless(grows, 'the delay does not grow with every payload step')))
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
                        note=_unless(abs(worst / (7 / 16) - 1) <= 0.01,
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
                        'differs', note=_unless(ok, 'a closed-loop eigenvalue in the right '
                                                'half plane')))
        # theta_rm -> G_coup through the closed motor loop and the plant, then G_coup ->
        # theta_rm through the controller (k Re'), with the sign of negative feedback
        plant, ctrl, _ = loop(variant, 3.0)
        servo = analog_servo(plant, ctrl.inner.config, passthrough())
        s_jw = 1j * np.logspace(-1, 4, 4000)
        nyq = -(servo.frequency_response(s_jw, 'g_coup', 0)
                * ctrl.outer.frequency_response(s_jw, 1))
        plt = _plt()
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
                        note=_unless(inside, 'the tip leaves the inset')))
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
                        note=_unless(slight, f'{dev_two:.3g} rad against {dev_one:.3g} rad: '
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
    _save(fig, out / 'ch4_two_mass.png')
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
    plt = _plt()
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
                    below=0.012, note=_unless(max(spreads) < 0.012,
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
                    dev_max, below=0.002, note=_unless(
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
                    note=_unless(noise_dev < 0.012, 'the noise moves the tip more than the '
                                 'inset shows')))
    more.append(('Fig. 4.13: command noise, RMS of V above 20 Hz with σ = 0.4476 N m, the '
                 'analog loop unsaturated (V; the lead terms 1/β, 1/δ with δ = 1e-4 s amplify '
                 'the noise far beyond the motor range)',
                 float(_hf_rms(noisy.t, noisy.command[0]))))
    axes[3].set_title('Fig. 4.13: strain-gauge noise', fontsize=9)
    _finish_tip_axes(fig, axes, out / 'ch4_sensitivity.png', 7)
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


def _finish_tip_axes(fig: Any, axes: Any, path: Path, legend_size: int) -> None:
    """Label, grid and legend a column of tip-angle axes, then save and close the figure."""
    for ax in axes:
        ax.set_ylabel('θt (rad)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=legend_size)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    _save(fig, path)
    _plt().close(fig)


def _unless(ok: bool, cause: str) -> str:
    """The cause of a row's difference, or nothing when it is reproduced."""
    return '' if ok else cause


def _hf_rms(t: Any, v: Any) -> float:
    from flexarm_core.study import command_noise
    return float(command_noise(t, v)[0])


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
    plt = _plt()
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
    _save(fig, out / 'ch5_estimates.png')
    plt.close(fig)
    worst = [float(np.max(np.abs(mean[t >= 0.4] / m - 1))) * 100
             for (t, mean, std), m in zip(traces, payloads)]
    rows.append(Row("Fig. 5.5: open loop, largest error of the window's mean estimate from "
                    '0.4 s to 1 s, 21.34 … 199.92 g (% of the payload) [thesis setup]',
                    'p. 127, Figs. 5.4-5.5', 'always below 4 %',
                    ' / '.join(f'{x:.3g}' for x in worst),
                    status='reproduced' if max(worst) < 4.0 else 'differs',
                    note=_unless(max(worst) < 4.0, 'the mean leaves the 4 % band at the tip '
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
    plt = _plt()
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
    _save(fig, out / 'ch5_open_loop.png')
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
    plt = _plt()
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
    _save(fig, out / 'ch5_closed_loop.png')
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
            note=_unless(ok, "accepted earlier: flexarm's rule (window 100, std < 15 % of "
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
                    note=_unless(abs(over_pd[-1] - 14.0) <= 0.5, 'the reconstructed '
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
                    note=_unless(float(np.max(over_ad)) < 0.5, 'the adaptive PD overshoots '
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
    plt = _plt()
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
    _save(fig, out / 'ch5_pd_adaptive.png')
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
                note=_unless(later, 'the hump does not come later for every heavier mass'))]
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
            note=_unless(inside,
                         f'the largest command is {v[k]:.3g} V at {payloads[k[0]] * 1e3:.2f} g, '
                         f't = {t[k[1]]:.3g} s: '
                         + ("the 1 rad step of Table 5.7's runs meets the PD on its first "
                            'sample' if t[k[1]] < 0.1 else
                            "the gains switch to the accepted estimate's there (the thesis' "
                            'switch has no bumpless transfer)')
                         + "; outside the plot's axis, and the thesis does not say which "
                           'reference or signal its plot shows: cause not found')))
    return rows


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
    plt = _plt()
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
    _save(fig, out / 'ch6_nonlinear.png')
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
    plt = _plt()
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
                    note=_unless(late < 0.1, 'the computed launch wave lags visibly')))
    calm = all(peaks['p = 0.1'] < peaks[lab] for lab in labels[1:])
    rows.append(Row('Fig. 6.9: tip overshoot on arrival, p = 0.1 / 0.5 / 2.5 / step (rad)',
                    'p. 152, Fig. 6.9', 'residual oscillation on arrival except for p = 0.1, '
                    'the least demanding ramp (the smallest)',
                    ' / '.join(f'{peaks[lab]:.3g}' for lab in labels),
                    status='reproduced' if calm else 'differs',
                    note=_unless(calm, 'a steeper reference arrives calmer than p = 0.1')))
    grows = abs(finals['p = 0.1']) < abs(finals['p = 2.5']) < abs(finals['step'])
    rows.append(Row('Fig. 6.9: final returning wave minus X_trgt/2 (6.6), p = 0.1 / 0.5 / '
                    '2.5 / step (rad)', 'p. 152, Fig. 6.9',
                    'a small error when the input is demanding',
                    ' / '.join(f'{finals[lab]:.3g}' for lab in labels),
                    status='reproduced' if grows else 'differs',
                    note=_unless(grows, 'the error does not grow with the steepness')))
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
                    note=_unless(worst < 1e-6, 'a returning wave ends off X_trgt/2')))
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
                    note=_unless(abs(after) < 1e-3, 'the second move leaves the error')))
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
                    note=_unless(abs(err_c) < 0.05 * abs(err_p), 'the element leaves most of '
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
    _save(fig, out / 'ch6_waves.png')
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
    plt = _plt()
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
                note=_unless(ok, 'Z = √(k m / 2) is not within 2 % of the best settling time '
                             'with less overshoot than the faster choices')),
            Row('Fig. 6.14: force waves, largest steady-state error over the five Z (rad)',
                'p. 158, (6.8)', 'the tip ends on the target', max(errs), below=1e-6,
                note=_unless(max(errs) < 1e-6, 'an impedance leaves an error'))]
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
                 note=_unless(lighter, 'the 20 g arm overshoots less than the nominal one')),
             Row('Fig. 6.17: settling (2 %) at 43.8 / 100 / 200 g (s)', 'p. 158, Fig. 6.17',
                 'bigger masses need more time to settle the payload',
                 ' / '.join(f'{settle_m[j]:.3g}' for j in (nominal, 3, 4)),
                 status='reproduced' if heavier else 'differs',
                 note=_unless(heavier, 'a heavier payload settles first')),
             Row('Fig. 6.17: largest steady-state error over 20-200 g (rad)', 'p. 158, Fig. 6.17',
                 'every payload ends on the target', max(errs_m), below=1e-6,
                 note=_unless(max(errs_m) < 1e-6, 'a payload does not reach the target'))]
    axes[0].set_title('Fig. 6.14: force waves, wave impedance Z, 43.76 g, step', fontsize=9)
    axes[1].set_title('Fig. 6.17: force waves for 43.8 g, plant payloads, step', fontsize=9)
    _finish_tip_axes(fig, axes, out / 'ch6_force.png', 8)
    return rows


def _small(x: float, fmt: str) -> str:
    """``x`` in ``fmt``, or "< 1e-9" below round-off's reach (a value the build decides)."""
    return '< 1e-9' if abs(x) < 1e-9 else format(x, fmt)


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
    small = _small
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
    plt = _plt()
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
                note=_unless(ok, 'c = √(k m) is not within 2 % of the best settling time with '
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
                    note=_unless(max(finals) < 1e-3, 'a payload does not reach the target')))
    later = all(b > a for a, b in zip(rise[1:], rise[2:]))
    rows.append(Row('Fig. 6.8: time to 98 % of the target at 20 / 60 / 100 / 200 g (s)',
                    'p. 149, Fig. 6.8', 'payloads above the nominal reach the target later',
                    ' / '.join(f'{x:.3g}' for x in rise),
                    status='reproduced' if later else 'differs',
                    note=_unless(later, 'not later for the heavier payloads')))
    slow_light = settle_m[0] > settle_m[1]
    rows.append(Row('Fig. 6.8: settling (2 %) at 20 g / 60 g (s)', 'p. 149, Fig. 6.8',
                    'the smaller payload takes more time to diminish the oscillation',
                    f'{settle_m[0]:.3g} / {settle_m[1]:.3g}',
                    status='reproduced' if slow_light else 'differs',
                    note=_unless(slow_light, 'the 20 g arm settles first on the single-mass '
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
                 note=_unless(p_r < p_i, 'the real actuator overshoots more')),
             Row('Fig. 6.7: wave absorb, 60.82 g: settling (2 %) with the ideal / the real '
                 'actuator (s)', 'p. 149, Fig. 6.7',
                 'the actuator slightly hampers the draining: more time to attenuate',
                 f'{s_i:.3g} / {s_r:.3g}', status='reproduced' if s_r > s_i else 'differs',
                 note=_unless(s_r > s_i, 'the real actuator settles first'))]
    axes[0].set_title('Fig. 6.6: wave absorb, damper c of G1(s), 60.82 g', fontsize=9)
    axes[1].set_title('Fig. 6.8: wave absorb, c = √(k m), payloads', fontsize=9)
    axes[2].set_title('Fig. 6.7: wave absorb, ideal (dashed) and real actuator, 60.82 g',
                      fontsize=9)
    _finish_tip_axes(fig, axes, out / 'ch6_linear.png', 8)
    return rows


def run(args: argparse.Namespace) -> int:
    """Write the chapters asked for, then the summary of every chapter page in ``out``."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chapters = {2: chapter2, 3: chapter3, 4: chapter4, 5: lambda o: chapter5(o, args.seeds),
                6: chapter6}
    wanted = [args.chapter] if args.chapter else sorted(chapters)
    for c in wanted:
        print(f'chapter {c} ...', flush=True)
        text = chapters[c](out).replace('\n\n', f'\n\n{ATTRIBUTION}\n\n', 1)
        (out / f'chapter{c}.md').write_text(text)
        print(f'  wrote {out / f"chapter{c}.md"}: ' + ', '.join(
            f'{n} {k}' for k, n in count_statuses(text).items()), flush=True)
    (out / 'README.md').write_text(summary(out))
    print(f'  wrote {out / "README.md"}', flush=True)
    return 0


def register(sub: Any) -> None:
    """Add ``reproduce`` to the ``flexarm`` parser."""
    p = sub.add_parser('reproduce', help="regenerate the thesis' tables and figures")
    p.add_argument('--chapter', type=int, choices=(2, 3, 4, 5, 6))
    p.add_argument('--out', default='docs/results')
    p.add_argument('--seeds', type=int, default=200, help='noise seeds per payload (Table 5.7)')
    p.set_defaults(func=run)
