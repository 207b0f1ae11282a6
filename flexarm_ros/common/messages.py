"""Stamps, QoS profiles, topic names and the messages the nodes share."""

from __future__ import annotations

import math
from typing import Any

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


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


def beam_markers(stamp: Any, frame_id: str, points: Any, reference: float, length: float,
                 payload: float) -> Any:
    """The ``beam/markers`` MarkerArray of one sample (the node and ``simulate --bag``).

    ``points``: the beam's chain, hub first, shape (n + 1, 2) in m
    (:func:`flexarm_core.beam.beam_points`); ``reference``: the tip reference (rad; NaN:
    none yet); ``length`` (m); ``payload`` (kg, the sphere's label).  Markers, all in
    ``frame_id`` with ``stamp``: ``beam`` (LINE_STRIP, id 0), ``payload`` (SPHERE at the
    last point, id 1), ``reference`` (LINE_STRIP hub -> L (cos r, sin r), id 2; DELETE when
    there is none), ``hub`` (CYLINDER, id 3).
    """
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    def marker(ns: str, kind: int, rgba: tuple[float, float, float, float]) -> Any:
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = frame_id
        m.ns, m.id, m.type, m.action = ns, len(out.markers), kind, Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        out.markers.append(m)
        return m
    out = MarkerArray()
    beam = marker('beam', Marker.LINE_STRIP, (0.12, 0.47, 0.71, 1.0))
    beam.scale.x = 0.01
    beam.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
    tip = marker('payload', Marker.SPHERE, (0.84, 0.15, 0.16, 1.0))
    tip.pose.position.x, tip.pose.position.y = float(points[-1][0]), float(points[-1][1])
    tip.scale.x = tip.scale.y = tip.scale.z = 0.04
    tip.text = f'{payload * 1e3:.4g} g'
    ghost = marker('reference', Marker.LINE_STRIP, (0.6, 0.6, 0.6, 0.6))
    ghost.scale.x = 0.004
    if math.isfinite(reference):
        ghost.points = [Point(), Point(x=length * math.cos(reference),
                                       y=length * math.sin(reference), z=0.0)]
    else:
        ghost.action = Marker.DELETE
    hub = marker('hub', Marker.CYLINDER, (0.2, 0.2, 0.2, 1.0))
    hub.scale.x = hub.scale.y = 0.06
    hub.scale.z = 0.04
    return out
