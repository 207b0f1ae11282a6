"""``python -m flexarm_ros.cli``: the ``flexarm`` command."""

import sys

from flexarm_ros.cli import main

sys.exit(main())
