"""Shared fixtures."""

import pytest

from flexarm_core.platforms import load_platform


@pytest.fixture(scope='session')
def carbon():
    return load_platform('carbon_fibre')


@pytest.fixture(scope='session')
def glass():
    return load_platform('glass_fibre')


@pytest.fixture(scope='module')
def ros_domain():
    """A ROS domain id held for this test module alone (flexarm_ros.domains)."""
    from flexarm_ros.domains import reserved_domain
    with reserved_domain() as d:
        yield d


@pytest.fixture()
def env(monkeypatch, ros_domain, request, tmp_path):
    """Environment of a test's ROS processes on the module's domain (localhost only).

    The processes the test starts quietly (flexarm_ros.processes) write their output into
    the test's directory; a failing test's report ends with the tail of each log.
    """
    from flexarm_ros import processes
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
        lines = path.read_text(errors='replace').splitlines()[-40:]
        rep.sections.append((f'process log {path.name} (last 40 lines)', '\n'.join(lines)))


@pytest.fixture()
def probe(env):
    """A listening node of the test process on the test's domain, ended after the test."""
    from rosprobe import Probe
    p = Probe()
    yield p
    p.close()
