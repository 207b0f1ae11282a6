"""ament_pep257, as ament_python's package template runs it (``colcon test`` included)."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parent.parent
# the ament convention, less what numpydoc docstrings do differently: the summary on the
# first line (D213), no blank line after the last section (D413), sections not repeating
# every argument (D417), summaries that are noun phrases ("The joint angle ...") or start
# with a code name ("rclpy's", "JointState") (D401, D402, D403)
NUMPYDOC = ['D213', 'D401', 'D402', 'D403', 'D413', 'D417']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257_finds_no_problem_in_the_docstrings():
    rc = main(argv=['--add-ignore', *NUMPYDOC, '--',
                    *(str(ROOT / p) for p in ('flexarm_core', 'flexarm_ros', 'test',
                                              'benchmarks', 'setup.py', 'dev.py'))])
    assert rc == 0, 'Found code style errors / warnings'
