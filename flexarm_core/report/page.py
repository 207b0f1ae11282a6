"""The report's page machinery: rows, tables, statuses, the summary, figure helpers.

Every table row of a chapter page is a :class:`Row`: the value the thesis prints (with
where), flexarm's value, the relative difference, and a status (:data:`STATUS_MEANING`).
Figures are written without a timestamp (regenerated PNGs are byte-identical).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import re
from typing import Any

import numpy as np

from flexarm_core.plotting import pyplot, save_figure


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


def finish_tip_axes(fig: Any, axes: Any, path: Path, legend_size: int) -> None:
    """Label, grid and legend a column of tip-angle axes, then save and close the figure."""
    for ax in axes:
        ax.set_ylabel('θt (rad)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=legend_size)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    save_figure(fig, path)
    pyplot().close(fig)


def unless(ok: bool, cause: str) -> str:
    """The cause of a row's difference, or nothing when it is reproduced."""
    return '' if ok else cause


def small_value(x: float, fmt: str) -> str:
    """``x`` in ``fmt``, or "< 1e-9" below round-off's reach (a value the build decides)."""
    return '< 1e-9' if abs(x) < 1e-9 else format(x, fmt)
