"""Where the package's data files (``config/``) live.

Search order: ``$FLEXARM_CONFIG``; the source tree (editable install or a checkout);
``<prefix>/share/flexarm_ros/config`` (pip or colcon install).
"""

from __future__ import annotations

import os
from pathlib import Path
import sys


def config_dir() -> Path:
    """Return the directory holding ``platforms/``, ``scenarios/`` and ``params/``."""
    env = os.environ.get('FLEXARM_CONFIG')
    if env:
        return Path(env)
    here = Path(__file__).resolve().parent.parent / 'config'
    if (here / 'platforms').is_dir():
        return here
    for prefix in (sys.prefix, sys.base_prefix):
        cand = Path(prefix) / 'share' / 'flexarm_ros' / 'config'
        if (cand / 'platforms').is_dir():
            return cand
    return here
