"""docs/nodes.md's tables are the nodes': regenerated here from the nodes and compared."""

from pathlib import Path

import pytest

pytest.importorskip('rclpy')

ROOT = Path(__file__).resolve().parent.parent


def test_the_nodes_page_lists_every_topic_and_parameter_the_nodes_declare(
        ros_domain, monkeypatch):
    from flexarm_ros.nodes.doc_page import generate, splice
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros_domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    page = (ROOT / 'docs' / 'nodes.md').read_text()
    fresh = splice(page, generate())
    assert fresh == page, 'docs/nodes.md is not what the nodes declare: run python -m ' \
        'flexarm_ros.nodes.doc_page'


def test_every_executable_has_its_section_and_every_parameter_a_description():
    from flexarm_ros.nodes import EXECUTABLES
    page = (ROOT / 'docs' / 'nodes.md').read_text()
    for exe in EXECUTABLES:
        assert f'### `{exe}`' in page, exe
    rows = [ln for ln in page.splitlines() if ln.startswith('| `') and ln.count('|') == 6]
    assert rows and all(ln.rstrip(' |').rsplit('|', 1)[1].strip() for ln in rows)
