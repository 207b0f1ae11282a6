"""The layers of the package, as contracts checked by import-linter (``.importlinter``).

The core never imports the ROS layer nor ROS 2 (not even indirectly), matplotlib only in
its plotting module, the nodes never the command line, and no two sibling modules import
each other round a cycle.
"""

from pathlib import Path
import subprocess
import sys

import pytest

pytest.importorskip('importlinter')

ROOT = Path(__file__).resolve().parent.parent
LINT = Path(sys.executable).parent / 'lint-imports'


def _lint(config):
    return subprocess.run([str(LINT), '--config', str(config), '--no-cache'], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_every_layer_contract_of_the_package_is_kept():
    out = _lint(ROOT / '.importlinter')
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    for name in ('The core never imports the ROS layer nor ROS 2 KEPT',
                 'In the core only flexarm_core.plotting imports matplotlib KEPT',
                 'The nodes and their plumbing never import the command line KEPT',
                 'No import cycle between sibling modules KEPT'):
        assert name in out.stdout
    assert 'Contracts: 4 kept, 0 broken.' in out.stdout


def test_a_contract_the_tree_breaks_is_reported_broken(tmp_path):
    # the checker reads this tree's imports: the ROS layer does import the core, so a
    # contract forbidding it fails, naming an import that breaks it
    cfg = tmp_path / 'broken.ini'
    cfg.write_text('[importlinter]\nroot_packages =\n    flexarm_core\n    flexarm_ros\n\n'
                   '[importlinter:contract:x]\nname = The nodes never import the core\n'
                   'type = forbidden\nsource_modules =\n    flexarm_ros.nodes\n'
                   'forbidden_modules =\n    flexarm_core\n')
    out = _lint(cfg)
    assert out.returncode == 1
    assert 'The nodes never import the core BROKEN' in out.stdout
    assert 'flexarm_ros.nodes.' in out.stdout and '-> flexarm_core' in out.stdout
