"""``flexarm reproduce``: the thesis' tables and figures (:mod:`flexarm_core.report`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from flexarm_core.report import chapter_page, CHAPTERS
from flexarm_core.report.page import ATTRIBUTION, count_statuses, summary


def run(args: argparse.Namespace) -> int:
    """Write the chapters asked for, then the summary of every chapter page in ``out``."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    wanted = [args.chapter] if args.chapter else list(CHAPTERS)
    for c in wanted:
        print(f'chapter {c} ...', flush=True)
        text = chapter_page(c, args.seeds)(out).replace('\n\n', f'\n\n{ATTRIBUTION}\n\n', 1)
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
