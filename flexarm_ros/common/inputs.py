"""Input checking: bad values held and counted, stamp joining, the run events."""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

from rclpy.node import Node

from flexarm_core.safety import HoldLast
from flexarm_ros.common.messages import LATCHED, RUN_EVENTS
from flexarm_ros.common.node import steady_timer
from flexarm_ros.common.safety import Diagnostics


class InputMonitor:
    """What a node does with bad input: hold, count, log throttled, report.

    Every value a node takes from a message goes through :meth:`take`: an unreadable field
    (``cause``) or a non-finite or absurd value (beyond
    :data:`flexarm_core.safety.INPUT_BOUND`) is counted per topic and cause, logged at
    most once a second, and replaced by the input's last good value
    (:class:`flexarm_core.safety.HoldLast`); None when there is none yet (the sample is
    skipped, and counted too).  ``/diagnostics`` (``<node>: inputs``) says WARN while bad
    input came in the last 2 s, OK otherwise, the counts in its values.
    """

    def __init__(self, node: Node) -> None:
        self.node = node
        self.hold = HoldLast()
        self.counts: dict[str, int] = {}
        self._last_bad = -math.inf
        self.diag = Diagnostics(node, 'inputs', node.get_name())
        steady_timer(node, 1.0, self.report)

    def take(self, topic: str, name: str, x: float, cause: str = '') -> float | None:
        """The value to use for input ``name`` (from ``topic``), None to skip the sample."""
        if not cause and self.hold.good(x):
            return self.hold.value(name, x)
        self.bad(topic, cause or 'non-finite or out-of-range value')
        held = self.hold.value(name, math.nan)
        if held is None:
            self.bad(topic, 'skipped: no good value to hold yet')
        return held

    def take_all(self, topic: str, name: str, xs: list[float],
                 cause: str = '') -> list[float] | None:
        """:meth:`take` for a vector input (held whole)."""
        if not cause and all(self.hold.good(x) for x in xs):
            return self.hold.values(name, xs)
        self.bad(topic, cause or 'non-finite or out-of-range value')
        held = self.hold.values(name, [math.nan])
        if held is None:
            self.bad(topic, 'skipped: no good value to hold yet')
        return held

    def bad(self, topic: str, cause: str) -> None:
        """Count one bad message (or field) of ``topic``."""
        key = f'{topic}: {cause}'
        self.counts[key] = self.counts.get(key, 0) + 1
        self._last_bad = time.monotonic()
        self.node.get_logger().warn(f'bad input on {topic}: {cause} (held or dropped, '
                                    f'{self.counts[key]} so far)', throttle_duration_sec=1.0)
        self.report()

    def report(self) -> None:
        """Publish the input state (on change, and once a second)."""
        recent = time.monotonic() - self._last_bad < 2.0
        self.diag.update('warn' if recent else 'ok',
                         'bad input held or dropped' if recent else '',
                         lambda: {**self.counts,
                                  **{f'held {k}': v for k, v in self.hold.held.items()}})

    @property
    def total(self) -> int:
        """Bad messages (and fields) so far."""
        return sum(self.counts.values())


class StampJoin:
    """Pairs the samples of several stamped inputs (a controller combines those of one stamp).

    ``add(name, stamp_ns, value)`` returns ``{name: value}`` for every input once all of them
    have arrived for that stamp (and forgets older, incomplete stamps), else None.  A stamp is
    completed once: inputs of the last completed stamp again (the plant repeating sample 0 at
    the lockstep start) return None, :meth:`repeated` tells them apart.  A stamp before it is
    refused (:meth:`old` is true for it; the caller counts it): a hand-made message (stamp
    0), a late duplicate, a stranger's stream.  A new run of the plant is an explicit event
    (:data:`RUN_EVENTS`): :meth:`restart`.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names = tuple(names)
        self._pending: dict[int, dict[str, Any]] = {}
        self.last: int | None = None          # the last completed stamp

    def repeated(self, key: int) -> bool:
        """True for the stamp completed last."""
        return key == self.last

    def old(self, key: int) -> bool:
        """True for a stamp before the last completed one (refused)."""
        return self.last is not None and key < self.last

    def restart(self) -> None:
        """Forget everything: a new run starts (its stamps begin again)."""
        self._pending.clear()
        self.last = None

    def add(self, name: str, key: int, value: Any) -> dict[str, Any] | None:
        """Store one input of sample ``key``; the complete sample when it is complete."""
        if self.repeated(key) or self.old(key):
            return None
        slot = self._pending.setdefault(key, {})
        slot[name] = value
        if len(slot) < len(self.names):
            if len(self._pending) > 200:          # a sample that never completed: the
                self._pending.pop(next(iter(self._pending)))     # oldest arrival goes
            return None
        for old in [k for k in self._pending if k <= key]:
            del self._pending[old]
        self.last = key
        return slot


class RunEvents:
    """The :data:`RUN_EVENTS` topic: published by the plant and the bridge, read by the rest.

    An event is ``{'run', 'event', 'sample', 'time', 'position'}``: the run's id, ``start``
    or ``reset``, the sample it happened at and its stamp (s), and the encoder angle the
    plant measured there (rad; where the arm is, for the nodes that hold it).  ``on_event``
    is called for every event but the first start a node sees (the run it starts with:
    nothing to start over), ``on_seen`` for every new event, that first start included;
    :attr:`latest` is the newest event read.
    """

    def __init__(self, node: Node, on_event: Callable[[dict[str, Any]], None] | None = None,
                 on_seen: Callable[[dict[str, Any]], None] | None = None) -> None:
        import json
        import uuid
        from std_msgs.msg import String
        self.node, self._json, self._string = node, json, String
        self.run = uuid.uuid4().hex[:12]
        self.seen: dict[str, Any] | None = None
        #: the key of the last event acted on (``run:event:sample``; '' before any): the
        #: nodes write it into the ``frame_id`` of what they publish after it (reference,
        #: stamped command), so the plant applies after a reset only what was computed
        #: after it, whatever the delivery order
        self.key = ''
        #: the newest event read (None before any), the first start included
        self.latest: dict[str, Any] | None = None
        if on_event is None:
            self.pub = node.create_publisher(String, RUN_EVENTS, LATCHED)
        else:
            self._cb = on_event
            self._seen_cb = on_seen
            node.create_subscription(String, RUN_EVENTS, self._on, LATCHED)

    def announce(self, event: str, sample: int, time_s: float, position: float) -> str:
        """Publish ``event`` ('start' | 'reset') at ``sample`` (stamp ``time_s``, s).

        ``position`` is the encoder's angle there (rad).  Returns the event's key.
        """
        self.pub.publish(self._string(data=self._json.dumps(
            {'run': self.run, 'event': event, 'sample': int(sample), 'time': float(time_s),
             'position': float(position)})))
        return f'{self.run}:{event}:{int(sample)}'

    def _on(self, msg: Any) -> None:
        try:
            ev = self._json.loads(msg.data)
            ev = {'run': str(ev['run']), 'event': str(ev['event']), 'sample': int(ev['sample']),
                  'time': float(ev['time']), 'position': float(ev['position'])}
            if not (ev['event'] in ('start', 'reset') and ev['sample'] >= 0 and
                    math.isfinite(ev['time']) and ev['time'] >= 0 and
                    HoldLast().good(ev['position'])):
                raise ValueError(ev)
        except (ValueError, KeyError, TypeError):
            self.node.get_logger().warn(f'unreadable {RUN_EVENTS} message: {msg.data!r}')
            return
        prev = self.seen
        if ev == prev:
            return
        self.seen = self.latest = ev
        if prev is not None or ev['event'] != 'start':   # the run a node starts with: nothing
            self.key = f"{ev['run']}:{ev['event']}:{ev['sample']}"     # to start over
            self._cb(ev)
        if self._seen_cb is not None:
            self._seen_cb(ev)
