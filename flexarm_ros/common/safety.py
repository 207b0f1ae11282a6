"""What keeps the arm safe in a node: publisher check, diagnostics, e-stop, command deadline."""

from __future__ import annotations

import time
from typing import Any, Callable

from rclpy.node import Node

from flexarm_ros.common.messages import DEADLINE, LATCHED
from flexarm_ros.common.node import declare_value


class CommandPublisherCheck:
    """Refusal of several motor_command publishers.

    The plant's and the bridge's rule: a sample is refused (0 V, counted in ``guard``,
    the publishers named in the log) while more than one publisher (DDS endpoint, told apart
    by its GID, whatever its node is called) sends commands on the topics of ``subs``
    together (``motor_command`` and ``motor_command/stamped``).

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
        infos = [p for t in self.topics for p in self.node.get_publishers_info_by_topic(t)]
        if len({bytes(p.endpoint_gid) for p in infos}) <= 1:
            return False
        names = sorted(f'{p.node_namespace.rstrip("/")}/{p.node_name}' for p in infos)
        self.guard.refuse_multiple(names)
        self.node.get_logger().error(f'{len(names)} publishers on {" / ".join(self.topics)} '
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
    with the reason, a start value (``-p``, a params file) as a set one: the plant's start
    ends naming the bound (:meth:`start_refusal`); a deadline that arrives below the default
    or after the start (new gains) lowers the limit in force (logged).  Owns the core
    :class:`flexarm_core.safety.CommandAge` rule.
    """

    def __init__(self, node: Node, default: int = 3) -> None:
        from std_msgs.msg import Int32
        from flexarm_core.safety import CommandAge
        self.node = node
        self.asked = declare_value(
            node, 'max_command_age', int(default), 'oldest stamped command applied (samples '
            'since the sample it answers); older ones are never applied (0 V, counted); at '
            "most the delay the controller's loop tolerates", 0, 1000)
        #: whether the value was given at the start (else the default, lowered to fit)
        self.given = 'max_command_age' in getattr(node, '_parameter_overrides', {})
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

    def start_refusal(self) -> str | None:
        """The reason to refuse the start value of ``max_command_age``, or None."""
        if self.given and self.tolerated is not None and self.asked > max(self.tolerated, 0):
            return (f'max_command_age {self.asked} samples is above the {self.tolerated} '
                    "samples of command delay the controller's loop tolerates (its "
                    f'{DEADLINE}): start refused')
        return None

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
