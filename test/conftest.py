"""Shared fixtures, and which modules a run collects.

``python3 dev.py test`` (and CI) sets ``FLEXARM_FULL_SUITE=1``: every module.  Without it
(``colcon test``, a bare ``pytest``) the modules that start node graphs as separate
processes (:data:`GRAPH_MODULES`) are not collected: lint, the core and the nodes built
in-process remain.  ``-m fast`` (``python3 dev.py test -m fast``) leaves out the slow core
modules too (:data:`SLOW_MODULES`): the edit-test loop, a few minutes.
"""

import os
from pathlib import Path
import signal

import pytest

from flexarm_core.platforms import load_platform

GRAPH_MODULES = ('test_bridge.py', 'test_graph.py', 'test_recording.py', 'test_launch.py',
                 'test_plugin.py',
                 'test_fail_safe_graph.py', 'test_readme.py', 'test_two_hosts.py',
                 'test_realtime.py', 'test_workspace.py')


SLOW_MODULES = ('test_identification.py', 'test_reproduce.py', 'test_wave.py',
                'test_trajectory.py', 'test_sweep.py', 'test_compare.py')
"""Modules of the core and the in-process nodes that take over half a minute each (the
identification's replays, the thesis report, the study): not in the ``fast`` tier."""


def pytest_collection_modifyitems(config, items) -> None:
    """Mark ``fast`` every test outside the graph and the slow modules (``-m fast``)."""
    for item in items:
        if item.path.name not in GRAPH_MODULES + SLOW_MODULES:
            item.add_marker(pytest.mark.fast)


def pytest_ignore_collect(collection_path: Path, config) -> bool | None:
    """Leave the node-graph modules out unless the full suite is asked for."""
    if os.environ.get('FLEXARM_FULL_SUITE') == '1':
        return None
    return True if collection_path.name in GRAPH_MODULES else None


def _interrupt(signum, _frame):
    raise KeyboardInterrupt(f'signal {signum}')


@pytest.fixture(autouse=True, scope='session')
def stoppable_by_sigint_and_sigterm():
    """The suite stops on SIGINT and SIGTERM, ending every process its tests started.

    rclpy.init() installs its own SIGINT/SIGTERM handlers, which shut the ROS context down
    instead of interrupting the run (colcon test could not be stopped: the next test
    started).  The test process's nodes are initialised without them, and SIGTERM raises
    KeyboardInterrupt like SIGINT, so pytest stops and the fixtures' finalizers end the
    node processes.
    """
    old = signal.signal(signal.SIGTERM, _interrupt)
    try:
        import rclpy
        from rclpy.signals import SignalHandlerOptions
    except ImportError:
        rclpy = None
    if rclpy is not None:
        original = rclpy.init

        def init(*args, **kwargs):
            kwargs.setdefault('signal_handler_options', SignalHandlerOptions.NO)
            return original(*args, **kwargs)
        rclpy.init = init
    yield
    if rclpy is not None:
        rclpy.init = original
    signal.signal(signal.SIGTERM, old)


@pytest.fixture(scope='session')
def carbon():
    return load_platform('carbon_fibre')


@pytest.fixture(scope='session')
def glass():
    return load_platform('glass_fibre')


@pytest.fixture(scope='module')
def ros_domain():
    """A ROS domain id held for this test module alone (flexarm_ros.graph.domains)."""
    from flexarm_ros.graph.domains import reserved_domain
    with reserved_domain() as d:
        yield d


@pytest.fixture()
def env(monkeypatch, ros_domain, request, tmp_path):
    """Environment of a test's ROS processes on the module's domain (localhost only).

    The processes the test starts quietly (flexarm_ros.graph.processes) write their output into
    the test's directory; a failing test's report ends with the tail of each log.
    """
    from flexarm_ros.graph import processes
    from rosprobe import isolated_env
    monkeypatch.setattr(processes, 'LOG_DIR', tmp_path / 'process-logs')
    request.node.process_logs = tmp_path / 'process-logs'
    return isolated_env(monkeypatch, ros_domain)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Append the tails of the test's process logs to the report of a failed test."""
    outcome = yield
    rep = outcome.get_result()
    logs = getattr(item, 'process_logs', None)
    if rep.when != 'call' or not rep.failed or logs is None or not logs.is_dir():
        return
    for path in sorted(logs.glob('*.log')):
        lines = path.read_text(errors='replace').splitlines()[-20:]
        rep.sections.append((f'process log {path.name} (last 20 lines)', '\n'.join(lines)))


@pytest.fixture()
def probe(env):
    """A listening node of the test process on the test's domain, ended after the test."""
    from rosprobe import Probe
    p = Probe()
    yield p
    p.close()
