"""The thesis report: the tables and figures of chapters 2 to 6 from flexarm_core.

``flexarm reproduce`` writes ``<out>/chapterN.md`` (one module per chapter here:
:mod:`~flexarm_core.report.chapter2` .. :mod:`~flexarm_core.report.chapter6`) with PNG
figures, and ``<out>/README.md`` with the counts of each status per chapter
(:func:`~flexarm_core.report.page.summary`).  Every table row is a
:class:`~flexarm_core.report.page.Row`: the value the thesis prints (with where), flexarm's
value, the relative difference, and a status
(:data:`~flexarm_core.report.page.STATUS_MEANING`):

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
is computed from the core (no ROS); the output is deterministic (fixed seeds).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

CHAPTERS = (2, 3, 4, 5, 6)
"""The chapters with a page."""


def chapter_page(chapter: int, seeds: int = 200) -> Callable[[Path], str]:
    """The function writing ``chapter``'s figures into a directory and returning its page.

    ``seeds``: noise seeds per payload of chapter 5's Table 5.7.
    """
    import importlib
    if chapter not in CHAPTERS:
        raise ValueError(f'chapter must be one of {CHAPTERS}, got {chapter!r}')
    module = importlib.import_module(f'flexarm_core.report.chapter{chapter}')
    fn = getattr(module, f'chapter{chapter}')
    if chapter == 5:
        return lambda out: fn(out, seeds)
    return fn
