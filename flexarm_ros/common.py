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
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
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
#: the last 1000 samples, so a reader that lags and keeps them all (the recorder) loses
#: nothing for 2 s at 500 Hz (a single-process lockstep run, ~8e4 messages/s).  The control
#: path reads keep-last 3 (``SAMPLES_IN``): a node that stalled answers the newest sample,
#: not a queue of old ones (lockstep has one sample in flight, realtime wants the freshest).
#: Depth does not affect matching: any of these endpoints matches any other.
SAMPLES_OUT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
SAMPLES_IN = QoSProfile(depth=3, reliability=ReliabilityPolicy.RELIABLE)

#: Topic of the stamped commands the controllers publish: sensor_msgs/JointState, joint
#: ``motor``, effort = volts, stamp = the stamp of the ``joint_states`` sample it answers.
STAMPED_COMMAND = 'motor_command/stamped'
#: Latched std_msgs/Int32: the command delay (samples) the publishing controller's loop
#: tolerates (:func:`flexarm_core.deadline.delay_margin`); bounds ``max_command_age``.
DEADLINE = 'motor_command/deadline'
#: Latched std_msgs/String (JSON ``{"run", "event", "sample"}``): the plant or the bridge
#: announces the start of a run and every ``~/reset`` of a trip; the other nodes re-seed on
#: it (no other message can make a node drop its state).
RUN_EVENTS = 'run_events'


def sample_of(stamp: Any, dt_ns: int) -> int:
    """The sample index of a stamp (the plant stamps sample k at k T, T = ``dt_ns``)."""
    return (stamp_ns(stamp) + dt_ns // 2) // dt_ns


def read_command(msg: Any, dt_ns: int) -> tuple[int, float, str]:
    """``(sample answered, volts, '')`` of a ``motor_command/stamped`` message.

    ``(-1, nan, cause)`` when it does not carry joint ``motor``'s effort readably.
    """
    volts, cause = read_joint(msg, 'motor', 'effort')
    return (-1, volts, cause) if cause else (sample_of(msg.header.stamp, dt_ns), volts, '')


def stamped_command(key: int, volts: float, event: str = '') -> Any:
    """The ``motor_command/stamped`` message answering the sample stamped ``key`` (ns).

    ``event``: the key of the last run event the controller acted on (in ``frame_id``).
    """
    msg = JointState()
    msg.header.frame_id = event
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(key), NS_PER_S)
    msg.name = ['motor']
    msg.effort = [float(volts)]
    return msg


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
    overrides = getattr(node, '_parameter_overrides', {})
    given = overrides.get(name)
    if given is not None and isinstance(value, float) and not isinstance(value, bool):
        from rclpy.parameter import Parameter
        if given.type_ == Parameter.Type.INTEGER:      # `duration:=2`: a double, as meant
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))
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


def freeze_startup_heap() -> int:
    """Move every object made so far out of the garbage collector's reach (``gc.freeze``).

    A node's process holds about 80,000 tracked objects once rclpy, numpy, scipy,
    python-control and the core are imported; a full collection of them took 22-53 ms here
    (11-26 samples at 500 Hz), and CPython runs one whenever the objects that survived
    collections grow by a quarter: a stall no realtime priority prevents.  Called once the
    node is built, before its loop: later full collections scan only what the loop made
    since (a full collection after the freeze: about 1 microsecond).  Nothing is leaked:
    frozen objects are only no longer scanned for cycles.  ``FLEXARM_GC_FREEZE=0`` leaves
    the collector as it is (for benchmarks/bench_graph.py's comparison).  Returns the
    number of objects frozen.
    """
    import gc
    import os
    if os.environ.get('FLEXARM_GC_FREEZE', '1') == '0':
        return 0
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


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
        freeze_startup_heap()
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
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        import sys                          # a start value of the wrong type or range
        print(f'error: {" ".join(str(exc).split())}', file=sys.stderr)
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
    """The :data:`RUN_EVENTS` topic: published by the plant and the bridge, read by the rest."""

    def __init__(self, node: Node, on_event: Callable[[dict[str, Any]], None] | None = None
                 ) -> None:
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
        if on_event is None:
            self.pub = node.create_publisher(String, RUN_EVENTS, LATCHED)
        else:
            self._cb = on_event
            node.create_subscription(String, RUN_EVENTS, self._on, LATCHED)

    def announce(self, event: str, sample: int) -> str:
        """Publish ``event`` ('start' | 'reset') at ``sample``; returns its key."""
        self.pub.publish(self._string(data=self._json.dumps(
            {'run': self.run, 'event': event, 'sample': int(sample)})))
        return f'{self.run}:{event}:{int(sample)}'

    def _on(self, msg: Any) -> None:
        try:
            ev = self._json.loads(msg.data)
            ev = {'run': str(ev['run']), 'event': str(ev['event']), 'sample': int(ev['sample'])}
        except (ValueError, KeyError, TypeError):
            self.node.get_logger().warn(f'unreadable {RUN_EVENTS} message: {msg.data!r}')
            return
        prev = self.seen
        if ev == prev:
            return
        self.seen = ev
        if prev is None and ev['event'] == 'start':
            return                 # the run this node starts with: nothing to start over
        self.key = f"{ev['run']}:{ev['event']}:{ev['sample']}"
        self._cb(ev)


class CommandPublisherCheck:
    """Refusal of several motor_command publishers.

    The plant's and the bridge's rule: a sample is refused (0 V, counted in ``guard``,
    the publishers named in the log) while more than one node publishes commands on the
    topics of ``subs`` together (``motor_command`` and ``motor_command/stamped``).

    Every sample looks at the publishers matched to ``subs`` (a cheap counter); every
    ``every``-th sample, and every sample while several are known, it also asks the graph
    for the publishers discovered but not matched yet.  The names are fetched only on
    refusal.
    """

    def __init__(self, node: Node, subs: Any, guard: Any, every: int = 25) -> None:
        self.node, self.guard, self.every = node, guard, int(every)
        self.subs = list(subs) if isinstance(subs, (list, tuple)) else [subs]
        self.topics: list[str] = [s.topic_name for s in self.subs]
        self.topic = self.topics[0]
        self._n = 0
        self._known_many = False

    def refused(self) -> bool:
        """True (and counted) when this sample is refused."""
        self._n += 1
        if self._known_many or self._n >= self.every:
            self._n = 0
            self._known_many = sum(self.node.count_publishers(t) for t in self.topics) > 1
        if not self._known_many and sum(s.get_publisher_count() for s in self.subs) <= 1:
            return False
        names = sorted({f'{p.node_namespace.rstrip("/")}/{p.node_name}' for t in self.topics
                        for p in self.node.get_publishers_info_by_topic(t)})
        if len(names) <= 1:
            return False
        self.guard.refuse_multiple(names)
        self.node.get_logger().error(f'{len(names)} nodes publish {" / ".join(self.topics)} '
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

    Declares ``limit_motor_angle`` (rad), ``limit_deflection`` (rad),
    ``limit_saturation_time`` (s), ``limit_tracking_error`` (rad) and ``limit_motor_speed``
    (rad/s), defaulting to the platform's ``limits`` (:meth:`Platform.safety_limits`),
    changeable live, and the ``~/reset`` service (std_srvs/Trigger) that clears a trip; owns
    the core :class:`flexarm_core.safety.DivergenceMonitor` (the deflection amplitude at the
    platform's first mode ``omega``).  A trip is logged once (rosout, error); ``on_reset``
    is called after a trip is cleared (the node announces it on :data:`RUN_EVENTS`).
    """

    KEYS = {'limit_motor_angle': 'motor_angle', 'limit_deflection': 'deflection',
            'limit_saturation_time': 'saturation_time',
            'limit_tracking_error': 'tracking_error', 'limit_motor_speed': 'motor_speed'}

    def __init__(self, node: Node, limits: Any, dt: float, omega: float | None = None,
                 on_reset: Callable[[], None] | None = None) -> None:
        from dataclasses import replace
        from std_srvs.srv import Trigger
        from flexarm_core.safety import DivergenceMonitor
        self.node = node
        self.on_reset = on_reset
        text = {'limit_motor_angle': 'trip (0 V, latched) beyond this motor angle (rad)',
                'limit_deflection': 'trip beyond this beam deflection amplitude, gauge G/c '
                                    'and its rate (rad)',
                'limit_saturation_time': 'trip when saturated longer than this (s)',
                'limit_tracking_error': 'trip when the tip is farther than this from the '
                                        'reference (rad)',
                'limit_motor_speed': 'trip beyond this motor speed, link side (rad/s)'}
        values = {key: declare_value(node, key, float(getattr(limits, field)), text[key],
                                     1e-6, 1e6) for key, field in self.KEYS.items()}
        self.monitor = DivergenceMonitor(
            replace(limits, **{self.KEYS[k]: v for k, v in values.items()}), dt, omega)
        self._logged = ''
        node.create_service(Trigger, '~/reset', self._on_reset)

    def update(self, theta_m: float, deflection: float, saturated: bool,
               reference: float | None = None) -> str:
        """:meth:`DivergenceMonitor.update`, logging a new trip once."""
        tripped = self.monitor.update(theta_m, deflection, saturated, reference)
        if tripped and tripped != self._logged:
            self._logged = tripped
            self.node.get_logger().error(tripped)
        return tripped

    def apply(self, params: list[Any]) -> None:
        """Take new limits from an accepted parameter change."""
        from dataclasses import replace
        new = {self.KEYS[p.name]: float(p.value) for p in params if p.name in self.KEYS}
        if new:
            self.monitor.limits = replace(self.monitor.limits, **new)

    def _on_reset(self, _req: Any, resp: Any) -> Any:
        was = self.monitor.tripped
        self.monitor.reset()
        self._logged = ''
        resp.success = True
        resp.message = f'cleared: {was}' if was else 'no trip to clear'
        if was:
            self.node.get_logger().warn(f'divergence trip cleared by ~/reset ({was})')
            if self.on_reset is not None:
                self.on_reset()
        return resp


class CommandDeadline:
    """``max_command_age`` of the plant and the bridge, bounded by the controller's deadline.

    Declares ``max_command_age`` (samples) and reads :data:`DEADLINE` (latched, from the
    controller): the delay the controller's loop tolerates.  A value above it is refused
    with the reason; a deadline that arrives below the value in force lowers the limit in
    force (logged).  Owns the core :class:`flexarm_core.safety.CommandAge` rule.
    """

    def __init__(self, node: Node, default: int = 3) -> None:
        from std_msgs.msg import Int32
        from flexarm_core.safety import CommandAge
        self.node = node
        self.asked = declare_value(
            node, 'max_command_age', int(default), 'oldest stamped command applied (samples '
            'since the sample it answers); older ones are never applied (0 V, counted); at '
            "most the delay the controller's loop tolerates", 0, 1000)
        self.tolerated: int | None = None
        self.rule = CommandAge(self.asked)
        node.create_subscription(Int32, DEADLINE, self._on_deadline, LATCHED)

    @property
    def limit(self) -> int:
        """The age limit in force (samples)."""
        return self.rule.max_age

    @property
    def tolerated_text(self) -> str:
        """The controller's deadline as known here (samples), 'unknown' before it arrives."""
        return 'unknown' if self.tolerated is None else str(self.tolerated)

    def check(self, params: list[Any]) -> str | None:
        """The reason to refuse a new ``max_command_age``, or None."""
        for p in params:
            if p.name == 'max_command_age' and self.tolerated is not None and \
                    int(p.value) > max(self.tolerated, 0):
                return (f'max_command_age {p.value} samples is above the {self.tolerated} '
                        "samples of command delay the controller's loop tolerates")
        return None

    def apply(self, params: list[Any]) -> None:
        """Take a new ``max_command_age``."""
        for p in params:
            if p.name == 'max_command_age':
                self.asked = int(p.value)
                self._set()

    def _set(self) -> None:
        lim = self.asked if self.tolerated is None else min(self.asked, max(self.tolerated, 0))
        if lim != self.rule.max_age:
            self.node.get_logger().info(f'stamped commands applied while at most {lim} '
                                        'samples old')
        self.rule.max_age = lim

    def _on_deadline(self, msg: Any) -> None:
        self.tolerated = int(msg.data)
        if self.tolerated < self.asked:
            self.node.get_logger().warn(
                f"the controller's loop tolerates {self.tolerated} samples of command delay: "
                f'max_command_age {self.asked} lowered to {max(self.tolerated, 0)}')
        self._set()


def realtime_setup(node: Node) -> None:
    """Declare ``realtime_priority`` and ``cpu_affinity`` and apply them to the process.

    ``realtime_priority`` > 0 puts every thread of the process (the executor's and the DDS
    threads) under SCHED_FIFO at that priority (``os.sched_setscheduler``, as ros2_control's
    controller manager does); ``cpu_affinity`` (e.g. ``'1'`` or ``'0,1'``) pins them.  Where
    the system refuses (no privilege, no RT budget), a warning says so and the node runs on
    at the normal priority.
    """
    import os
    prio = declare_value(node, 'realtime_priority', 0, "SCHED_FIFO priority of the node's "
                         'threads (1-98); 0 = normal scheduling', 0, 98, read_only=True)
    cpus = declare_value(node, 'cpu_affinity', '', "CPUs for the node's threads, e.g. '1' or "
                         "'0,1'; empty = any", read_only=True)
    tids = [int(t) for t in os.listdir('/proc/self/task')] if os.path.isdir(
        '/proc/self/task') else [0]
    if cpus:
        try:
            want = {int(c) for c in str(cpus).split(',') if c.strip()}
            for tid in tids:
                os.sched_setaffinity(tid, want)
            node.get_logger().info(f'threads pinned to CPUs {sorted(want)}')
        except (ValueError, OSError) as exc:
            node.get_logger().warn(f'cpu_affinity {cpus!r} not applied: {exc}')
    if prio > 0:
        try:
            # plain SCHED_FIFO: the threads DDS creates later inherit it (with
            # SCHED_RESET_ON_FORK they started at SCHED_OTHER: bench_graph's answers of
            # their own sample fell from 99.5 % to 92 %); the planner process is started
            # from a thread set to SCHED_OTHER for the fork (planner.normal_policy)
            for tid in tids:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(int(prio)))
            node.get_logger().info(f'{len(tids)} threads at SCHED_FIFO priority {prio}')
        except (OSError, AttributeError) as exc:
            node.get_logger().warn(f'realtime_priority {prio} refused by the system ({exc}): '
                                   'running at the normal priority')
