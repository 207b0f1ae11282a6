"""``flexarm compare``: the comparison study's page (:mod:`flexarm_core.study.compare`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from flexarm_core.study.compare import write_page


def run(args: argparse.Namespace) -> int:
    """Run the study and write the page."""
    page = write_page(Path(args.out), args.seeds, args.scheduler)
    print(f'wrote {page} and its figures', flush=True)
    return 0


def register(sub: Any) -> None:
    """Add ``compare`` to the ``flexarm`` parser."""
    p = sub.add_parser('compare', help='the thesis controllers against input shaping and LQR')
    p.add_argument('--out', default='docs/results')
    p.add_argument('--seeds', type=int, default=3, help='noise seeds per payload')
    p.add_argument('--scheduler', help='address of a dask scheduler (default: in-process)')
    p.set_defaults(func=run)
