"""ROS domain ids that no other run on this machine uses at the same time.

The tests, the benchmarks and ``flexarm demo`` all take their ``ROS_DOMAIN_ID`` here, from
``domain_coordinator`` (ros-jazzy-domain-coordinator, what ROS 2's own test suites use): an
id in 1-100 is held for as long as a TCP port of the ephemeral range (32768 + id) is bound
by the holder, so two suites, or a suite and a demo, never share a domain.  Fast DDS maps
domain d to UDP ports 7400 + 250 d: ids up to 101 stay below the ephemeral range.
"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator


@contextlib.contextmanager
def reserved_domain() -> Iterator[int]:
    """Hold a free domain id for the ``with`` block."""
    from domain_coordinator import domain_id
    with domain_id() as d:
        yield int(d)


def localhost_env(domain: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """An environment on ``domain`` whose DDS discovery stays on this machine."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env
