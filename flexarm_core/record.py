"""A bounded record of a run: the newest ``capacity`` samples of a few channels.

A node that records its run (``plant_sim``'s ``record_path``) must not grow without bound
on a run of hours: the record keeps the newest ``capacity`` rows in preallocated arrays
(8 bytes a value) and counts the rows it let go.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from flexarm_core.validate import non_negative_int


class RingRecord:
    """The newest ``capacity`` rows of the channels ``keys`` (floats).

    Parameters
    ----------
    keys : sequence of str
        Channel names.
    capacity : int
        Rows kept, >= 1; older rows are dropped (counted in :attr:`dropped`).
    """

    def __init__(self, keys: Sequence[str], capacity: int) -> None:
        cap = non_negative_int(capacity, 'record capacity', low=1)
        self.keys = tuple(keys)
        self._data = np.zeros((cap, len(self.keys)))
        self._n = 0                      # rows appended so far

    @property
    def capacity(self) -> int:
        """Rows kept."""
        return int(self._data.shape[0])

    @property
    def dropped(self) -> int:
        """Rows appended and let go (the oldest)."""
        return max(self._n - self.capacity, 0)

    def __len__(self) -> int:
        return min(self._n, self.capacity)

    def append(self, *values: float) -> None:
        """Append one row, a value per channel in the order of :attr:`keys`."""
        self._data[self._n % self.capacity] = values
        self._n += 1

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """Each channel's kept rows, oldest first (copies), shape (len(self),)."""
        cap = self.capacity
        if self._n <= cap:
            rows = self._data[:self._n]
        else:
            i = self._n % cap
            rows = np.concatenate((self._data[i:], self._data[:i]))
        return {k: rows[:, j].copy() for j, k in enumerate(self.keys)}
