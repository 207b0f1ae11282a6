"""``flexarm topic | node | service | goal``: the ros2cli verbs of a user's first hour.

Same names, arguments and output shapes as ``ros2 topic list|echo|hz|pub``, ``ros2 node
list`` and ``ros2 service call`` where ros2cli has them, for machines without ros2cli (the
PyPI ROS wheels).  ``flexarm goal ANGLE`` publishes a goal to the trajectory server and
waits for its ``reference/status`` answer (exit 0 accepted, 1 refused).
"""

from __future__ import annotations

import argparse
import array
import importlib
import math
import os
import signal
import sys
import time
from typing import Any

import yaml

from flexarm_core.errors import ConfigError


def message_class(type_name: str) -> Any:
    """``pkg/msg/Name`` (or ``pkg/Name``, ``pkg/srv/Name``) to its Python class."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or parts[1] not in ('msg', 'srv'):
        raise ConfigError(f'expected a type like sensor_msgs/msg/JointState, got {type_name!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f'unknown type {type_name!r}: {exc}') from exc


def to_data(msg: Any) -> Any:
    """A message as plain data (mappings, lists, numbers, strings), field order kept."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: to_data(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array)) or type(msg).__name__ == 'ndarray':
        return [to_data(x) for x in msg]
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def fill(msg: Any, data: Any, where: str = '') -> Any:
    """Set the fields of ``msg`` from plain data (``ros2 topic pub`` values)."""
    if data is None:
        return msg
    if not isinstance(data, dict):
        raise ConfigError(f'{where or "values"}: expected a mapping of fields, got {data!r}')
    fields = msg.get_fields_and_field_types()
    for key, value in data.items():
        if key not in fields:
            raise ConfigError(f'{where}{key}: {type(msg).__name__} has no such field '
                              f'(fields: {", ".join(fields)})')
        current = getattr(msg, key)
        if hasattr(current, 'get_fields_and_field_types'):
            fill(current, value, f'{where}{key}.')
        else:
            try:
                setattr(msg, key, value)
            except (TypeError, ValueError, AssertionError) as exc:
                raise ConfigError(f'{where}{key}: {exc}') from exc
    return msg


class _Session:
    """An rclpy node of the command, ended on exit."""

    def __init__(self, name: str) -> None:
        import rclpy
        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node(f'{name}_{os.getpid()}')

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and self.rclpy.ok():
            left = max(0.0, end - time.monotonic())
            self.rclpy.spin_once(self.node, timeout_sec=min(0.05, left))

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


#: Fast DDS's default period of a participant's discovery announcements (s): lease 20 s,
#: announcement every 3 s after the first five at 0.1 s
ANNOUNCEMENT_PERIOD = 3.0


def _node_list(args: argparse.Namespace) -> int:
    s = _Session('flexarm_node_list')
    try:
        own = s.node.get_name()

        def current() -> list[str]:
            return sorted({f'{ns.rstrip("/")}/{n}' for n, ns in
                           s.node.get_node_names_and_namespaces() if n != own})
        # discovery of a busy graph can take longer than the spin time: go on (up to 15 s
        # more) until the list has stayed the same for one DDS participant announcement
        # period and a half second more.  A participant whose answer to our first
        # announcements was lost (UDP on a loaded machine) is heard at its next periodic
        # announcement, at most ANNOUNCEMENT_PERIOD later (CI saw plant_sim missing from a
        # list judged complete after 2 s of quiet).  An empty graph is printed once nothing
        # has answered for the spin time plus that window.
        quiet_for = ANNOUNCEMENT_PERIOD + 0.5
        start = time.monotonic()
        names, since = current(), start
        while True:
            s.spin(0.1)
            now, latest = time.monotonic(), current()
            if latest != names:
                names, since = latest, now
            quiet = now - since >= (quiet_for if names else args.spin_time + quiet_for)
            if now - start >= args.spin_time and (quiet or now - start >= args.spin_time + 15.0):
                break
        for n in names:
            print(n)
        return 0
    finally:
        s.close()


def _topic_types(s: _Session) -> dict[str, list[str]]:
    return dict(s.node.get_topic_names_and_types())


def _topic_list(args: argparse.Namespace) -> int:
    s = _Session('flexarm_topic_list')
    try:
        s.spin(args.spin_time)
        for name, types in sorted(_topic_types(s).items()):
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
        return 0
    finally:
        s.close()


def _resolve_type(s: _Session, topic: str, given: str | None, wait: float) -> Any:
    if given:
        return message_class(given)
    end = time.monotonic() + wait
    while time.monotonic() < end:
        types = _topic_types(s).get(topic)
        if types:
            return message_class(types[0])
        s.spin(0.1)
    raise ConfigError(f'could not determine the type of {topic}: no publisher seen in '
                      f'{wait:g} s (give the type)')


def _qos(reliability: str, s: _Session | None = None, topic: str = '') -> Any:
    """The reader's QoS, adapted to the publishers as ros2 topic echo does.

    Transient-local (a latched topic's last message) when every publisher of ``topic``
    offers it.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    rel = ReliabilityPolicy.BEST_EFFORT if reliability == 'best_effort' else \
        ReliabilityPolicy.RELIABLE
    dur = DurabilityPolicy.VOLATILE
    if s is not None:
        pubs = s.node.get_publishers_info_by_topic(topic)
        if pubs and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                        for p in pubs):
            dur = DurabilityPolicy.TRANSIENT_LOCAL
    return QoSProfile(depth=100, reliability=rel, durability=dur)


def _stopped() -> list[int]:
    """SIGINT/SIGTERM set a flag instead of raising inside rclpy callbacks."""
    flag: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda n, _f: flag.append(n))
    return flag


def _topic_echo(args: argparse.Namespace) -> int:
    s = _Session('flexarm_topic_echo')
    stop = _stopped()
    try:
        cls = _resolve_type(s, args.topic, args.type, args.spin_time)
        count = [0]

        def cb(msg: Any) -> None:
            if args.once and count[0]:
                return
            data = to_data(msg)
            if args.field:
                for part in args.field.split('.'):
                    data = data[part]
            try:
                print(yaml.safe_dump(data, sort_keys=False, default_flow_style=False,
                                     width=1 << 20).rstrip('\n').removesuffix('\n...'))
                print('---', flush=True)
            except BrokenPipeError:            # `| head`: the reader has gone
                stop.append(signal.SIGPIPE)
            count[0] += 1
        s.node.create_subscription(cls, args.topic, cb, _qos(args.qos_reliability, s, args.topic))
        end = time.monotonic() + args.timeout if args.timeout else math.inf
        while not stop and time.monotonic() < end and not (args.once and count[0]):
            s.spin(0.05)
        return 0 if count[0] or not args.once else 1
    finally:
        s.close()


def _topic_hz(args: argparse.Namespace) -> int:
    s = _Session('flexarm_topic_hz')
    stop = _stopped()
    try:
        cls = _resolve_type(s, args.topic, args.type, args.spin_time)
        times: list[float] = []
        sub = s.node.create_subscription(cls, args.topic,
                                         lambda _m: times.append(time.monotonic()),
                                         _qos(args.qos_reliability))
        # the duration counts from the match with a publisher: a new reader on a loaded
        # machine can take seconds to be matched (CI: a 3 s measurement saw nothing), and
        # the rate of a topic is not "no messages" because discovery was slow
        wait = time.monotonic() + args.spin_time + 10.0
        while not stop and sub.get_publisher_count() == 0 and time.monotonic() < wait:
            s.spin(0.05)
        end = time.monotonic() + args.duration if args.duration else math.inf
        nxt = time.monotonic() + 1.0
        while not stop and time.monotonic() < end:
            s.spin(0.05)
            if time.monotonic() >= nxt:
                nxt += 1.0
                win = times[-args.window:]
                if len(win) < 2:
                    print('no new messages', flush=True)
                    continue
                d = [b - a for a, b in zip(win, win[1:])]
                mean = sum(d) / len(d)
                std = math.sqrt(sum((x - mean) ** 2 for x in d) / len(d))
                print(f'average rate: {1.0 / mean:.3f}\n\tmin: {min(d):.3f}s max: '
                      f'{max(d):.3f}s std dev: {std:.5f}s window: {len(win)}', flush=True)
        return 0
    finally:
        s.close()


def _topic_pub(args: argparse.Namespace) -> int:
    cls = message_class(args.type)
    msg = fill(cls(), yaml.safe_load(args.values) if args.values else None)
    s = _Session('flexarm_topic_pub')
    stop = _stopped()
    try:
        pub = s.node.create_publisher(cls, args.topic, _qos(args.qos_reliability))
        times = 1 if args.once else args.times
        wait = args.wait_matching_subscriptions if args.wait_matching_subscriptions is not None \
            else (1 if times else 0)
        end = time.monotonic() + 10.0
        while pub.get_subscription_count() < wait and time.monotonic() < end and not stop:
            s.spin(0.05)
        print('publisher: beginning loop\n', flush=True)
        n = 0
        while not stop and (not times or n < times):
            pub.publish(msg)
            n += 1
            print(f'publishing #{n}: {msg}\n', flush=True)
            if times and n >= times:
                break
            s.spin(1.0 / args.rate)
        if times:
            # let the reliable reader take the last message before the node goes
            from rclpy.duration import Duration
            pub.wait_for_all_acked(Duration(seconds=3))
        return 0
    finally:
        s.close()


def _service_call(args: argparse.Namespace) -> int:
    cls = message_class(args.type)
    req = fill(cls.Request(), yaml.safe_load(args.values) if args.values else None)
    s = _Session('flexarm_service_call')
    try:
        cli = s.node.create_client(cls, args.service)
        if not cli.wait_for_service(timeout_sec=args.timeout):
            print(f'flexarm service call: service {args.service} not available',
                  file=sys.stderr)
            return 2
        print(f'requester: making request: {req!r}\n', flush=True)
        fut = cli.call_async(req)
        s.rclpy.spin_until_future_complete(s.node, fut, timeout_sec=args.timeout)
        if not fut.done():
            print(f'flexarm service call: {args.service} did not answer', file=sys.stderr)
            return 2
        print(f'response:\n{fut.result()!r}\n', flush=True)
        return 0
    finally:
        s.close()


def _goal(args: argparse.Namespace) -> int:
    """Send a goal with a deadline: it must start before ``--timeout`` runs out.

    The goal goes on ``goal/stamped`` stamped with the latest ROS time (the graph's
    ``/clock``) at which its move may start: ``--timeout`` from the moment it is sent.  A
    goal the client gave up on is never executed: the server refuses it at the start
    sample once the deadline has passed.  Finding the server and the clock has its own
    time, ``--wait`` (s), which the deadline does not spend.
    """
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    for name, value, ok in (('--timeout', args.timeout, args.timeout > 0),
                            ('--wait', args.wait, args.wait >= 0)):
        if not (ok and math.isfinite(value)):
            print(f'flexarm goal: {name} must be {"> 0" if name == "--timeout" else ">= 0"} '
                  f's, got {value:g}', file=sys.stderr)
            return 2
    s = _Session('flexarm_goal')
    try:
        ns = args.namespace.rstrip('/')
        answers: list[str] = []
        clock: list[tuple[int, float]] = []        # (ROS time ns, wall time) of the last tick
        s.node.create_subscription(String, f'{ns}/reference/status',
                                   lambda m: answers.append(m.data), 10)
        s.node.create_subscription(
            Clock, '/clock', lambda m: clock.__setitem__(slice(None), [(
                m.clock.sec * 1_000_000_000 + m.clock.nanosec, time.monotonic())]), 1)
        pub = s.node.create_publisher(JointState, f'{ns}/goal/stamped', 10)
        found = time.monotonic() + args.wait
        while time.monotonic() < found and (
                pub.get_subscription_count() < 1 or not clock
                or s.node.count_publishers(f'{ns}/reference/status') < 1):
            s.spin(0.05)
        if pub.get_subscription_count() < 1:
            print(f'flexarm goal: no trajectory server listens on {ns}/goal/stamped',
                  file=sys.stderr)
            return 2
        if not clock:
            print('flexarm goal: no /clock from the graph: cannot give the goal a deadline',
                  file=sys.stderr)
            return 2
        s.spin(0.3)                                   # the status reader matched
        sent = time.monotonic()
        end = sent + args.timeout
        ros_ns, wall = clock[0]
        deadline = ros_ns + int(max(0.0, end - wall) * 1e9)
        goal = JointState(name=['tip'], position=[float(args.angle)])
        goal.header.stamp.sec, goal.header.stamp.nanosec = divmod(deadline, 1_000_000_000)
        pub.publish(goal)
        while not answers and time.monotonic() < end:
            s.spin(0.02)
        if not answers:
            print(f'flexarm goal: no answer on {ns}/reference/status within {args.timeout:g} s: '
                  f'the goal expires at {deadline * 1e-9:.6g} s (ROS time) and will not start '
                  'after it', file=sys.stderr)
            return 2
        print(f'{answers[0]} (answered in {time.monotonic() - sent:.3f} s)')
        return 0 if answers[0].startswith('accepted') else 1
    finally:
        s.close()


def register(sub: Any) -> None:
    """Add ``topic``, ``node``, ``service`` and ``goal`` to the ``flexarm`` parser."""
    t = sub.add_parser('topic', help='list, echo, hz, pub (like ros2 topic)')
    tsub = t.add_subparsers(dest='verb', required=True)
    p = tsub.add_parser('list', help='the topics of the graph')
    p.add_argument('-t', '--show-types', action='store_true')
    p.add_argument('--spin-time', type=float, default=2.0, help='discovery time (s)')
    p.set_defaults(func=_topic_list)
    for verb, func in (('echo', _topic_echo), ('hz', _topic_hz)):
        p = tsub.add_parser(verb)
        p.add_argument('topic')
        p.add_argument('type', nargs='?', help='e.g. sensor_msgs/msg/JointState (default: '
                       'from the graph)')
        p.add_argument('--qos-reliability', choices=('reliable', 'best_effort'),
                       default='reliable')
        p.add_argument('--spin-time', type=float, default=5.0,
                       help='time to find the topic type (s)')
        if verb == 'echo':
            p.add_argument('--once', action='store_true', help='one message, then exit')
            p.add_argument('--field', help='print only this field (dotted)')
            p.add_argument('--timeout', type=float, default=0.0, help='s; 0 = until Ctrl-C')
        else:
            p.add_argument('--window', '-w', type=int, default=10000)
            p.add_argument('--duration', type=float, default=0.0,
                           help='s from the match with a publisher; 0 = until Ctrl-C')
        p.set_defaults(func=func)
    p = tsub.add_parser('pub', help='publish a message')
    p.add_argument('topic')
    p.add_argument('type')
    p.add_argument('values', nargs='?', help="YAML, e.g. '{data: 0.5}'")
    p.add_argument('-1', '--once', action='store_true')
    p.add_argument('-t', '--times', type=int, default=0, help='0 = until Ctrl-C')
    p.add_argument('-r', '--rate', type=float, default=1.0, help='Hz')
    p.add_argument('-w', '--wait-matching-subscriptions', type=int, default=None)
    p.add_argument('--qos-reliability', choices=('reliable', 'best_effort'),
                   default='reliable')
    p.set_defaults(func=_topic_pub)
    n = sub.add_parser('node', help='list (like ros2 node)')
    nsub = n.add_subparsers(dest='verb', required=True)
    p = nsub.add_parser('list')
    p.add_argument('--spin-time', type=float, default=2.0, help='discovery time (s)')
    p.set_defaults(func=_node_list)
    sv = sub.add_parser('service', help='call (like ros2 service)')
    ssub = sv.add_subparsers(dest='verb', required=True)
    p = ssub.add_parser('call')
    p.add_argument('service')
    p.add_argument('type', help='e.g. std_srvs/srv/Trigger')
    p.add_argument('values', nargs='?')
    p.add_argument('--timeout', type=float, default=10.0)
    p.set_defaults(func=_service_call)
    g = sub.add_parser('goal', help='send a goal angle (rad) to the trajectory server and '
                       'wait for its accepted/refused answer')
    g.add_argument('angle', type=float)
    g.add_argument('--namespace', default='/flexarm')
    g.add_argument('--timeout', type=float, default=10.0,
                   help='seconds from sending the goal to its answer; the goal carries this '
                   'deadline and is never executed after it')
    g.add_argument('--wait', type=float, default=10.0,
                   help='seconds to find the trajectory server and the /clock first')
    g.set_defaults(func=_goal)
