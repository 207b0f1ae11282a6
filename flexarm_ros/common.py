"""Shared helpers of the flexarm nodes: time stamps, parameters, main()."""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from flexarm_core.errors import FlexarmError

NS_PER_S = 1_000_000_000

#: QoS of ``payload``: reliable and transient-local (latched), so a node that joins late
#: (a controller started after the estimate, a recorder, a test) still gets the current
#: estimate.  Publisher and every subscriber must use it (transient-local subscribers do not
#: match volatile publishers).
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


#: QoS of the per-sample topics (sensors, torque, reference, command): reliable.  Writers keep
#: the last 1000 samples, so a reader that lags loses nothing for 2 s at 500 Hz (a recorder
#: behind a single-process lockstep run, ~8e4 messages/s); readers keep 50, so a node that
#: stalled in realtime catches up on 0.1 s of samples, not more.  Depth does not affect
#: matching: any of these endpoints matches any other.
SAMPLES_OUT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
SAMPLES_IN = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def to_stamp(t: float) -> tuple[int, int]:
    """Seconds to (sec, nanosec), rounded to the nanosecond."""
    ns = int(round(t * NS_PER_S))
    return ns // NS_PER_S, ns % NS_PER_S


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces/Time as integer nanoseconds (the key that matches samples)."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def set_stamp(header: Any, t: float) -> None:
    """Write t (s) into a std_msgs/Header stamp."""
    header.stamp.sec, header.stamp.nanosec = to_stamp(t)


def applied_stamped(t: float, volts: float) -> Any:
    """``motor_command/applied_stamped``: joint ``motor``, effort = the volts held from t (s)."""
    msg = JointState()
    set_stamp(msg.header, t)
    msg.name = ['motor']
    msg.effort = [float(volts)]
    return msg


def descriptor(description: str, lo: float | None = None, hi: float | None = None,
               read_only: bool = False, integer: bool = False) -> ParameterDescriptor:
    """ParameterDescriptor with a range when bounds are given."""
    d = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None and hi is not None:
        if integer:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


def declare_value(node: Node, name: str, value: Any, description: str,
                  lo: float | None = None, hi: float | None = None,
                  read_only: bool = False) -> Any:
    """Declare ``name`` with a descriptor; returns the (possibly overridden) value."""
    if isinstance(value, bool):
        desc = descriptor(description, read_only=read_only)
        desc.type = ParameterType.PARAMETER_BOOL
    elif isinstance(value, int):
        desc = descriptor(description, lo, hi, read_only, integer=True)
    elif isinstance(value, float):
        desc = descriptor(description, lo, hi, read_only)
    else:
        desc = descriptor(description, read_only=read_only)
    return node.declare_parameter(name, value, desc).value


def steady_timer(node: Node, period: float, callback: Callable[[], None]) -> Any:
    """A timer on the steady clock, whatever ``use_sim_time`` says.

    A timer on ROS time does not fire before the first ``/clock``; the start handshake
    (controllers offering ``motor_command``, the plant publishing ``/clock`` only once a
    command publisher is matched) and the watchdogs must not wait on it.
    """
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def refuse(reason: str) -> SetParametersResult:
    """A refused parameter change with its reason."""
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    """An accepted parameter change."""
    return SetParametersResult(successful=True)


def finite(x: float) -> bool:
    """True for a finite float."""
    return isinstance(x, (int, float)) and math.isfinite(x)


def make_executor() -> Any:
    """The executor the nodes spin in.

    rclpy's EventsExecutor when available (2x the loop rate here, ROS-NOTES), else the
    SingleThreadedExecutor; ``FLEXARM_EXECUTOR=single`` forces the latter.  Always spun with
    a finite timeout (an EventsExecutor spun without one never returns).
    """
    import os
    if os.environ.get('FLEXARM_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def flush_publishers(nodes: Sequence[Node], timeout: float = 3.0) -> bool:
    """Wait for the readers' acknowledgments.

    Before a node goes: wait until the reliable readers acknowledged what its publishers
    sent (rclpy's ``wait_for_all_acked``), ``timeout`` s for all of them together.

    A node that ends right after its last publication (the plant at the end of a lockstep
    run) would otherwise take its last samples with it from a reader that lags (a recorder
    in another process).  Readers acknowledge on the writer's heartbeat, so this can take up
    to a heartbeat period (Fast DDS: 3 s; 1.5-2.2 s measured for joint_states).  Returns
    False on timeout or when the context is already shut down.
    """
    end = time.monotonic() + timeout
    for node in nodes:
        for pub in list(node.publishers):
            left = end - time.monotonic()
            if left <= 0:
                return False
            try:
                if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                    return False
            except Exception:           # the context is gone (SIGINT, SIGTERM): nothing to do
                return False
    return True


def spin_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None,
              loop: Callable[[Node, SingleThreadedExecutor], None] | None = None) -> int:
    """The ros2/demos main(): init, spin, catch Ctrl-C/shutdown, destroy, try_shutdown."""
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        executor = make_executor()
        executor.add_node(node)
        if loop is not None:
            loop(node, executor)
        else:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # a SIGINT that lands inside a callback called from the EventsExecutor's C++ code
        # comes out as pybind's "Unable to convert call argument": a shutdown all the same
        if rclpy.ok():
            raise
    except FlexarmError as exc:            # a refused start value: say why, no traceback
        import sys
        print(f'error: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            if rclpy.ok():
                flush_publishers([node])
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


class FlexarmNode(Node):
    """A node whose parameters behave as ``ros2 param`` users expect.

    Every change is checked in the on-set callback (``check(params) -> reason | None``
    of the subclass, building the core configuration where one exists) before anything
    is applied, and applied in the post-set callback (``apply(params)``): a refused change
    leaves nothing behind.  A name the node does not declare is refused with the names it
    does (rclpy's own refusal reads ``undeclared parameter(s): []``).
    """

    def __init__(self, name: str, **kwargs: Any) -> None:
        kwargs.setdefault('allow_undeclared_parameters', True)
        super().__init__(name, **kwargs)
        self._declared_done = False
        self.add_on_set_parameters_callback(self._on_set_checked)
        self.add_post_set_parameters_callback(self._on_set_applied)

    def declared(self) -> None:
        """Call once every parameter is declared.

        The start values (overrides, params files) pass :meth:`check` or the node is not
        built; from then on, unknown names are refused.
        """
        from flexarm_core.errors import ConfigError
        reason = self.check([self.get_parameter(n) for n in self._parameters])
        if reason:
            raise ConfigError(f'{self.get_fully_qualified_name()}: {reason}')
        self._declared_done = True

    def check(self, params: list[Any]) -> str | None:
        """The reason to refuse ``params`` (a change of declared parameters), or None."""
        return None

    def apply(self, params: list[Any]) -> None:
        """Apply an accepted change."""

    def _on_set_checked(self, params: list[Any]) -> SetParametersResult:
        if not self._declared_done:
            return accept()                        # declarations at construction
        unknown = [p.name for p in params if not self.has_parameter(p.name)]
        if unknown:
            names = ', '.join(sorted(self._parameters))
            return refuse(f'{self.get_fully_qualified_name()} has no parameter '
                          f'{", ".join(unknown)} (it has: {names})')
        reason = self.check(params)
        return refuse(reason) if reason else accept()

    def _on_set_applied(self, params: list[Any]) -> None:
        if self._declared_done:
            self.apply(params)


def read_joint(msg: Any, joint: str, field: str = 'position') -> tuple[float, str]:
    """Read ``field`` of ``joint`` from a sensor_msgs/JointState.

    Returns ``(value, '')``, or ``(nan, cause)`` for a message that does not carry it
    readably (the joint missing or named twice, ``name`` and ``field`` of unequal length).
    """
    names = msg.name
    if joint not in names:
        return math.nan, f'no joint {joint!r}'
    values = getattr(msg, field)
    if len(values) != len(names):
        return math.nan, f'{len(names)} names but {len(values)} {field} values'
    if names.count(joint) > 1:
        return math.nan, f'joint {joint!r} named twice'
    return float(values[names.index(joint)]), ''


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
        from flexarm_core.safety import HoldLast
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
    """Pairs the samples of several stamped inputs.

    Pairs the samples of several stamped inputs: a controller combines samples of the
    same stamp.

    ``add(name, stamp_ns, value)`` returns ``{name: value}`` for every input once all of them
    have arrived for that stamp (and forgets older, incomplete stamps), else None.  A stamp is
    completed once: inputs of the last completed stamp again (the plant repeating sample 0 at
    the lockstep start) return None, :meth:`repeated` tells them apart.  A stamp before it is
    a new run (a restarted plant): the join starts over.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names = tuple(names)
        self._pending: dict[int, dict[str, Any]] = {}
        self.last: int | None = None          # the last completed stamp

    def repeated(self, key: int) -> bool:
        """True for the stamp completed last."""
        return key == self.last

    def add(self, name: str, key: int, value: Any) -> dict[str, Any] | None:
        """Store one input of sample ``key``; the complete sample when it is complete."""
        if self.repeated(key):
            return None
        if self.last is not None and key < self.last:      # a new run: start over
            self._pending.clear()
            self.last = None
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


class CommandPublisherCheck:
    """Refusal of several motor_command publishers.

    The plant's and the bridge's rule: a sample is refused (0 V, counted in ``guard``,
    the publishers named in the log) while more than one node publishes ``sub``'s topic.

    Every sample looks at the publishers matched to ``sub`` (a cheap counter); every
    ``every``-th sample, and every sample while several are known, it also asks the graph
    for the publishers discovered but not matched yet.  The names are fetched only on
    refusal.
    """

    def __init__(self, node: Node, sub: Any, guard: Any, every: int = 25) -> None:
        self.node, self.sub, self.guard, self.every = node, sub, guard, int(every)
        self.topic: str = sub.topic_name
        self._n = 0
        self._known_many = False

    def refused(self) -> bool:
        """True (and counted) when this sample is refused."""
        self._n += 1
        if self._known_many or self._n >= self.every:
            self._n = 0
            self._known_many = self.node.count_publishers(self.topic) > 1
        if not self._known_many and self.sub.get_publisher_count() <= 1:
            return False
        pubs = self.node.get_publishers_info_by_topic(self.topic)
        names = sorted({f'{p.node_namespace.rstrip("/")}/{p.node_name}' for p in pubs})
        if len(names) <= 1:
            return False
        self.guard.refuse_multiple(names)
        self.node.get_logger().error(f'{len(names)} nodes publish {self.topic} '
                                     f'({", ".join(names)}): applying 0 V',
                                     throttle_duration_sec=1.0)
        return True


class Diagnostics:
    """``/diagnostics`` as ``diagnostic_updater`` publishes it, for one task of a node.

    The status is named ``<node>: <task>``, stamped with the node's clock, published once
    a second and at once when its level or message changes (:meth:`update` is cheap to
    call every sample: the values are built only when a message goes out).
    """

    LEVELS = {'ok': 0, 'warn': 1, 'error': 2}

    def __init__(self, node: Node, task: str, hardware_id: str, period: float = 1.0) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        self.node, self.hardware_id, self.period = node, hardware_id, float(period)
        self.name = f'{node.get_name()}: {task}'
        self.pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._last: tuple[str, str] | None = None
        self._next = 0.0

    def update(self, level: str, message: str, values: Callable[[], dict[str, Any]],
               force: bool = False) -> bool:
        """Publish ``level`` ('ok' | 'warn' | 'error') and ``message`` if due; True if sent."""
        now = time.monotonic()
        key = (level, message)
        if not force and key == self._last and now < self._next:
            return False
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        st = DiagnosticStatus()
        st.name = self.name
        st.hardware_id = self.hardware_id
        st.level = bytes([self.LEVELS[level]])
        st.message = message or 'ok'
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values().items()]
        arr.status = [st]
        self.pub.publish(arr)
        self._last, self._next = key, now + self.period
        return True


class EStop:
    """The divergence e-stop of a node that drives the motor (plant_sim, hardware_bridge).

    Declares ``limit_motor_angle`` (rad), ``limit_deflection`` (rad) and
    ``limit_saturation_time`` (s), defaulting to the platform's ``limits``, changeable live,
    and the ``~/reset`` service (std_srvs/Trigger) that clears a trip; owns the core
    :class:`flexarm_core.safety.DivergenceMonitor`.
    """

    KEYS = {'limit_motor_angle': 'motor_angle', 'limit_deflection': 'deflection',
            'limit_saturation_time': 'saturation_time'}

    def __init__(self, node: Node, limits: Any, dt: float) -> None:
        from dataclasses import replace
        from std_srvs.srv import Trigger
        from flexarm_core.safety import DivergenceMonitor
        self.node = node
        text = {'limit_motor_angle': 'trip (0 V, latched) beyond this motor angle (rad)',
                'limit_deflection': 'trip beyond this beam deflection, gauge G/c (rad)',
                'limit_saturation_time': 'trip when saturated longer than this (s)'}
        values = {key: declare_value(node, key, float(getattr(limits, field)), text[key],
                                     1e-6, 1e6) for key, field in self.KEYS.items()}
        self.monitor = DivergenceMonitor(
            replace(limits, **{self.KEYS[k]: v for k, v in values.items()}), dt)
        node.create_service(Trigger, '~/reset', self._on_reset)

    def apply(self, params: list[Any]) -> None:
        """Take new limits from an accepted parameter change."""
        from dataclasses import replace
        new = {self.KEYS[p.name]: float(p.value) for p in params if p.name in self.KEYS}
        if new:
            self.monitor.limits = replace(self.monitor.limits, **new)

    def _on_reset(self, _req: Any, resp: Any) -> Any:
        was = self.monitor.tripped
        self.monitor.reset()
        resp.success = True
        resp.message = f'cleared: {was}' if was else 'no trip to clear'
        if was:
            self.node.get_logger().warn(f'divergence trip cleared by ~/reset ({was})')
        return resp
