"""The plant's and the bridge's command rule (flexarm_core.safety)."""

import math

import pytest

from flexarm_core.safety import CommandGuard


def test_a_refused_non_finite_command_is_an_error_that_clears_with_the_next_good_one():
    g = CommandGuard(2.0)
    assert g.apply(math.nan) == 0.0 and g.apply(math.inf) == 0.0
    assert g.level == 'error' and g.fault.startswith('non-finite')
    assert g.apply(0.5) == 0.5
    assert (g.level, g.fault) == ('ok', '')
    assert g.counters()['non_finite'] == 2          # the history stays counted


def test_the_watchdog_is_a_warning_that_clears_when_commands_resume():
    g = CommandGuard(2.0)
    g.watchdog_fault(0.05)
    assert g.level == 'warn' and '0.05 s' in g.fault
    assert g.apply(None) == 0.0 and g.level == 'warn'     # still no command: still held
    g.apply(1.0)
    assert g.level == 'ok' and g.counters()['watchdog'] == 1


@pytest.mark.parametrize('cmd, applied', [(3.0, 2.0), (-7.5, -2.0), (2.0, 2.0), (-1.25, -1.25)])
def test_commands_are_saturated_to_the_motor_range(cmd, applied):
    g = CommandGuard(2.0)
    assert g.apply(cmd) == applied
    assert g.counters()['saturated'] == int(abs(cmd) > 2.0)
