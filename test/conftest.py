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
def env(monkeypatch, ros_domain):
    """Environment of a test's ROS processes on the module's domain (localhost only)."""
    from rosprobe import isolated_env
    return isolated_env(monkeypatch, ros_domain)


@pytest.fixture()
def probe(env):
    """A listening node of the test process on the test's domain, ended after the test."""
    from rosprobe import Probe
    p = Probe()
    yield p
    p.close()
