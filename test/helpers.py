"""Helpers for tests: frequency estimation and small simulation set-ups."""

import numpy as np


def zero_crossing_frequency(t, y):
    """Mean frequency (rad/s) from linearly interpolated upward zero crossings."""
    y = np.asarray(y) - np.mean(y)
    idx = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    periods = np.diff(tc)
    return 2 * np.pi / np.mean(periods)
