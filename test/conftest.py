"""Shared fixtures."""

import pytest

from flexarm_core.platforms import load_platform


@pytest.fixture(scope='session')
def carbon():
    return load_platform('carbon_fibre')


@pytest.fixture(scope='session')
def glass():
    return load_platform('glass_fibre')
