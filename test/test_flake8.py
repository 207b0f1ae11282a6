"""ament_flake8, as ament_python's package template runs it (``colcon test`` included)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8_finds_no_problem_with_the_ament_settings():
    # setup.cfg holds ament_flake8's own settings (99 columns, single quotes, Google import
    # order) and names the package's modules as the application's for the import order
    rc, errors = main_with_errors(argv=[
        '--config', str(ROOT / 'setup.cfg'),
        *(str(ROOT / p) for p in ('flexarm_core', 'flexarm_ros', 'test', 'benchmarks',
                                  'setup.py', 'dev.py'))])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
