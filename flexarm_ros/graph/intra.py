"""Intra-process delivery between the flexarm nodes of one process.

What rclcpp's intra-process communication does for a component container, for the
``flexarm launch --single-process`` graph: a message published on a volatile topic reaches
the subscriptions of the same process by a direct call, in publication order, without
serialisation or the DDS round trip; DDS still carries it to every subscriber outside the
process (a recorder, ``ros2 topic echo``, a test).  Every endpoint also exists in DDS, so
the graph (``ros2 node info``, matching, the plant's start handshake and its
multiple-publisher refusal) sees the same nodes and topics as without it.

Rules (as rclcpp's, where Python allows):

* Local subscribers of a topic that has a publisher in this process take that topic from
  the process only: the DDS copy of a local message (sent because someone outside listens)
  is dropped, and so is any other DDS publisher's message on that topic.  (rclpy has no
  ``ignore_local_publications``; a second publisher of such a topic is a misconfigured
  graph, which the plant refuses for ``motor_command``.)
* Subscribers must not modify a received message: it is the publisher's object, shared.
* Only volatile topics go through here; latched (transient-local) ones stay on DDS.
* Callbacks run in the thread that publishes (the single executor's thread), breadth
  first: a callback that publishes queues the new deliveries behind the current ones.

Enable it with :func:`enable` before the nodes are built; nodes create their per-sample
endpoints with :func:`publisher` and :func:`subscription`, which fall back to plain rclpy
endpoints when it is not enabled.
"""

from __future__ import annotations

from collections import deque
from typing import Any, Callable

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

_BUS: 'IntraProcess | None' = None


class IntraProcess:
    """The per-process registry of local subscriptions and the delivery queue."""

    def __init__(self) -> None:
        self.subs: dict[str, list[Callable[[Any], None]]] = {}
        self.n_pubs: dict[str, int] = {}
        self._queue: deque[tuple[Callable[[Any], None], Any]] = deque()
        self._busy = False
        self.delivered = 0

    def deliver(self, topic: str, msg: Any) -> None:
        """Queue ``msg`` for every local subscriber of ``topic`` and run the queue."""
        subs = self.subs.get(topic)
        if not subs:
            return
        q = self._queue
        for cb in subs:
            q.append((cb, msg))
        if self._busy:
            return                       # the outer deliver() runs it
        self._busy = True
        try:
            while q:
                cb, m = q.popleft()
                self.delivered += 1
                cb(m)
        except BaseException:
            q.clear()
            raise
        finally:
            self._busy = False


class LocalPublisher:
    """An rclpy publisher whose messages also (and first) reach local subscribers."""

    REFRESH = 8
    """Publications between two looks at the subscribers matched outside the process (the
    first publication looks; a subscriber matched later misses at most this many)."""

    def __init__(self, bus: IntraProcess, pub: Any, n_local_dds: Callable[[], int]) -> None:
        self.bus = bus
        self.dds = pub
        self.topic_name: str = pub.topic_name
        self._n_local = n_local_dds
        self._left = 0
        self._outside = False

    def publish(self, msg: Any) -> None:
        """Deliver to the process, and over DDS when a subscriber outside it is matched."""
        self._left -= 1
        if self._left <= 0:
            self._left = self.REFRESH
            self._outside = self.dds.get_subscription_count() > self._n_local()
        if self._outside:
            self.dds.publish(msg)
        self.bus.deliver(self.topic_name, msg)

    def get_subscription_count(self) -> int:
        """Matched subscriptions, local ones included (as rclpy's)."""
        return self.dds.get_subscription_count()

    @property
    def handle(self) -> Any:
        """The rclpy handle (as rclpy's Publisher)."""
        return self.dds.handle


class LocalSubscription:
    """An rclpy subscription also registered for local delivery."""

    def __init__(self, sub: Any) -> None:
        self.dds = sub
        self.topic_name: str = sub.topic_name

    def get_publisher_count(self) -> int:
        """Matched publishers (DDS; local ones included)."""
        return self.dds.get_publisher_count()


def enable() -> IntraProcess:
    """Turn intra-process delivery on for the nodes built from now on in this process."""
    global _BUS
    _BUS = IntraProcess()
    return _BUS


def disable() -> None:
    """Turn it off again (nodes built before keep their endpoints)."""
    global _BUS
    _BUS = None


def _volatile(qos: Any) -> bool:
    return not (isinstance(qos, QoSProfile) and
                qos.durability == DurabilityPolicy.TRANSIENT_LOCAL)


def publisher(node: Node, msg_type: Any, topic: str, qos: Any) -> Any:
    """``node.create_publisher``, through the process when intra-process delivery is on."""
    pub = node.create_publisher(msg_type, topic, qos)
    b = _BUS
    if b is None or not _volatile(qos):
        return pub
    name = pub.topic_name
    b.n_pubs[name] = b.n_pubs.get(name, 0) + 1
    return LocalPublisher(b, pub, lambda: len(b.subs.get(name, ())))


def subscription(node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None],
                 qos: Any) -> Any:
    """``node.create_subscription``, through the process when intra-process delivery is on."""
    b = _BUS
    if b is None or not _volatile(qos):
        return node.create_subscription(msg_type, topic, callback, qos)
    holder: dict[str, str] = {}

    def from_dds(msg: Any) -> None:
        if b.n_pubs.get(holder['topic'], 0):
            return                      # the topic is taken from the process
        callback(msg)

    sub = node.create_subscription(msg_type, topic, from_dds, qos)
    holder['topic'] = sub.topic_name
    b.subs.setdefault(sub.topic_name, []).append(callback)
    return LocalSubscription(sub)
