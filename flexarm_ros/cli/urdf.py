"""``flexarm urdf``: the URDF of an arm (motor joint, beam segments, payload), for RViz.

``flexarm urdf --platform carbon_fibre > arm.urdf`` prints the URDF of a platform (a name in
config/platforms or a platform file, an identified one included); robot_state_publisher
takes it as ``robot_description`` and ``beam_visualizer``'s ``beam/joint_states`` as its
joint angles (:func:`flexarm_core.beam.urdf`).  ``config/urdf/`` ships the platforms'.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Any


def _urdf(args: argparse.Namespace) -> int:
    from flexarm_core.beam import urdf
    from flexarm_core.platforms import load_platform
    arm = load_platform(args.platform)
    text = urdf(arm.link.length, name=f'flexarm_{arm.name}',
                comment=f'generated: flexarm urdf --platform {args.platform}')
    if args.out:
        Path(args.out).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


def register(sub: Any) -> None:
    """Add ``urdf`` to the ``flexarm`` parser."""
    p = sub.add_parser('urdf', help='the URDF of an arm (for robot_state_publisher and RViz)')
    p.add_argument('--platform', default='carbon_fibre', help='platform name or file')
    p.add_argument('--out', help='write here instead of stdout')
    p.set_defaults(func=_urdf)
