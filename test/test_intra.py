"""Intra-process delivery (flexarm_ros.graph.intra): order and re-entrancy, without DDS."""

import pytest

pytest.importorskip('rclpy')

from flexarm_ros.graph.intra import IntraProcess  # noqa: E402


def test_deliveries_run_breadth_first_in_publication_order():
    bus = IntraProcess()
    seen = []

    def relay(msg):
        seen.append(('relay', msg))
        bus.deliver('/b', msg * 10)        # published from inside a callback: queued

    bus.subs['/a'] = [relay, lambda m: seen.append(('a2', m))]
    bus.subs['/b'] = [lambda m: seen.append(('b', m))]
    bus.deliver('/a', 1)
    bus.deliver('/a', 2)
    assert seen == [('relay', 1), ('a2', 1), ('b', 10), ('relay', 2), ('a2', 2), ('b', 20)]
    assert bus.delivered == 6
    bus.deliver('/nobody', 3)               # a topic without local subscribers: nothing
    assert bus.delivered == 6


def test_a_failing_callback_raises_to_the_publisher_and_leaves_nothing_queued():
    bus = IntraProcess()
    seen = []

    def boom(msg):
        bus.deliver('/b', msg)
        raise RuntimeError('callback failed')

    bus.subs['/a'] = [boom]
    bus.subs['/b'] = [seen.append]
    with pytest.raises(RuntimeError, match='callback failed'):
        bus.deliver('/a', 1)
    bus.deliver('/b', 2)                    # the queued copy of 1 was dropped
    assert seen == [2]
