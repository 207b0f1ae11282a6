"""The bounded record of a run (plant_sim's record_path)."""

import numpy as np
import pytest

from flexarm_core.errors import ConfigError
from flexarm_core.record import RingRecord


def test_the_record_keeps_every_row_until_it_is_full_then_the_newest():
    r = RingRecord(('t', 'v'), 4)
    for k in range(3):
        r.append(k, 10 * k)
    np.testing.assert_array_equal(r.arrays()['t'], [0, 1, 2])
    assert len(r) == 3 and r.dropped == 0
    for k in range(3, 11):
        r.append(k, 10 * k)
    got = r.arrays()
    np.testing.assert_array_equal(got['t'], [7, 8, 9, 10])          # oldest first
    np.testing.assert_array_equal(got['v'], [70, 80, 90, 100])
    assert len(r) == 4 and r.dropped == 7 and r.capacity == 4


def test_the_memory_of_a_record_is_fixed_at_its_start():
    r = RingRecord(('a', 'b', 'c'), 1000)
    before = r._data.nbytes
    for k in range(5000):
        r.append(k, k, k)
    assert r._data.nbytes == before == 1000 * 3 * 8


def test_a_record_of_no_rows_is_refused_naming_its_capacity():
    with pytest.raises(ConfigError, match='record capacity.*must be an integer >= 1'):
        RingRecord(('t',), 0)
