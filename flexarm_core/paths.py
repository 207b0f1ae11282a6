"""Where the package's data files (``config/``, ``launch/``) live.

One rule, :func:`share_dir`: ``$FLEXARM_SHARE`` if set; else the package's share directory
from the ament index (``ament_index_python.get_package_share_directory('flexarm_ros')``)
when the running ``flexarm_core`` is the one installed in that prefix (a colcon install
space, with or without ``--symlink-install``); else the source tree this module sits in (a
checkout, ``pip install -e``); else ``<sys.prefix>/share/flexarm_ros`` (a plain ``pip
install``, whose data_files land there).
"""

from __future__ import annotations

import os
from pathlib import Path
import sys

PACKAGE = 'flexarm_ros'


def _source_tree() -> Path | None:
    root = Path(__file__).resolve().parent.parent
    return root if (root / 'config' / 'platforms').is_dir() else None


def _ament_share() -> Path | None:
    """The share directory of ``flexarm_ros`` in the ament index, or None."""
    if not os.environ.get('AMENT_PREFIX_PATH'):
        return None
    try:
        from ament_index_python.packages import (get_package_share_directory,
                                                 PackageNotFoundError)
    except ImportError:
        return None
    try:
        share = Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, ValueError, LookupError):
        return None
    return share if (share / 'config' / 'platforms').is_dir() else None


def share_dir() -> Path:
    """The directory holding ``config/`` (platforms, scenarios, params) and ``launch/``.

    The ament index wins over the source tree: a package built with colcon reads its
    installed data, as every ROS package does.
    """
    env = os.environ.get('FLEXARM_SHARE')
    if env:
        return Path(env)
    for cand in (_ament_share(), _source_tree()):
        if cand is not None:
            return cand
    for prefix in (sys.prefix, sys.base_prefix):
        cand = Path(prefix) / 'share' / PACKAGE
        if (cand / 'config' / 'platforms').is_dir():
            return cand
    raise FileNotFoundError(
        f'flexarm: cannot find the {PACKAGE} data (config/platforms): not in the ament index '
        f'(AMENT_PREFIX_PATH), not beside {Path(__file__).parent}, not under {sys.prefix}/'
        f'share/{PACKAGE}; set FLEXARM_SHARE')


def config_dir() -> Path:
    """``share_dir() / 'config'``: ``platforms/``, ``scenarios/``, ``params/``."""
    return share_dir() / 'config'
