"""``flexarm simulate ... --bag OUT``: an offline run written as the graph records it.

The bag (rosbag2, MCAP, metadata version 9, written with the rosbags library as the
recorder writes) holds, per sample k at simulated time t_k (header stamps and bag times
alike): ``/clock``; ``joint_states`` (joint ``motor``: the encoder angle);
``strain_gauge/raw`` (the amplifier's volts, torque.z); ``ground_truth/joint_states``
(``motor``, ``tip``: positions, velocities, effort = coupling torque on ``motor``);
``reference`` (``tip``, ``tip_d34`` as the trajectory server publishes it);
``coupling_torque`` (the calibrated torque the controller used, frame ``beam_root``);
``tip/joint_states`` (the tip estimate (2.68)); ``motor_command/stamped`` (the controller's
request, JointState effort, stamped with the sample it answers), ``motor_command/applied``
(after saturation, std_msgs/Float64 at t_k), and
``motor_command/applied_stamped`` (joint ``motor``, effort = the applied volts, stamped t_k);
``beam/markers`` (the beam as ``beam_visualizer`` draws it from the same sensors, at 30 Hz
of simulated time).
Topics live under ``namespace`` (default ``/flexarm``, the graph's).  Only the first run of
a batch is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flexarm_core.errors import ConfigError

DISPLAY_RATE = 30.0
"""Hz of simulated time: the markers' rate, beam_visualizer's default."""


def write_bag(result: Any, scenario: Any, path: str | Path, namespace: str = '/flexarm',
              storage: str = 'mcap', overrides: list[str] | None = None) -> dict[str, int]:
    """Write the first run of ``result`` (a SimulationResult) to a new bag at ``path``.

    The bag's custom metadata names the scenario (``flexarm.scenario``, as the recorder
    does) and the ``--set`` overrides of the run (``flexarm.overrides``, a JSON list), so
    ``flexarm analyze`` and ``flexarm identify`` rebuild the same platform.  Returns the
    messages written per topic.  Raises ConfigError when ``path`` exists.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    from flexarm_core.estimation import tip_estimate
    out = Path(path)
    if out.exists():
        raise ConfigError(f'{out} exists: a bag is never overwritten', key='--bag')
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    JointState, Float64 = T['sensor_msgs/msg/JointState'], T['std_msgs/msg/Float64']
    WrenchStamped, Wrench = T['geometry_msgs/msg/WrenchStamped'], T['geometry_msgs/msg/Wrench']
    Vector3, Clock = T['geometry_msgs/msg/Vector3'], T['rosgraph_msgs/msg/Clock']
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    from flexarm_ros.bag.topics import TOPICS
    # no payload estimator offline, no manual command
    offline = set(TOPICS) - {'payload', 'payload/std', 'motor_command'}
    topics = {(n if n.startswith('/') else f'{ns}/{n}'): t for n, t in TOPICS.items()
              if n in offline}
    gauge = scenario.sensors().gauge
    o = result.outputs
    theta_m, theta_t = o['theta_m'][0], o['theta_t'][0]
    w_m, w_t, g_true = o['omega_m'][0], o['omega_t'][0], o['g_coup'][0]
    g_meas = result.measured_g_coup[0]
    raw = gauge.gain * g_meas + gauge.offset        # the amplifier's volts behind g_meas
    enc = result.measured_theta_m[0]
    tip_est = tip_estimate(enc, g_meas, scenario.platform.link.stiffness)
    ref = result.reference
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(out, version=9, storage_plugin=plugin)
    if scenario.source:
        writer.set_custom_data('flexarm.scenario', str(Path(scenario.source).resolve()))
    if overrides:
        import json
        writer.set_custom_data('flexarm.overrides', json.dumps(list(overrides)))
    writer.open()
    counts = dict.fromkeys(topics, 0)
    try:
        conns = {name: writer.add_connection(name, typ, typestore=ts)
                 for name, typ in topics.items()}
        z = np.zeros(0)
        dt_ns = int(round(scenario.sample_time * 1e9))

        def put(name: str, msg: Any, stamp: int) -> None:
            writer.write(conns[name], stamp, ts.serialize_cdr(msg, topics[name]))
            counts[name] += 1

        markers = f'{ns}/beam/markers'
        every = max(int(round(1.0 / (DISPLAY_RATE * scenario.sample_time))), 1)
        length = scenario.platform.link.length

        def put_markers(k: int, ns_t: int) -> None:
            # the node's own message (rclpy), serialised as the recorder writes it
            from builtin_interfaces.msg import Time as RosTime
            from rclpy.serialization import serialize_message
            from flexarm_core.beam import beam_points
            from flexarm_ros.common.messages import beam_markers
            if abs(tip_est[k] - enc[k]) > 1.0:
                return                          # beyond what the beam is drawn for
            msg = beam_markers(RosTime(sec=ns_t // 1_000_000_000, nanosec=ns_t % 1_000_000_000),
                               'flexarm_base', beam_points(enc[k], tip_est[k], length),
                               float(ref[k, 0]), length, scenario.payload)
            writer.write(conns[markers], ns_t, serialize_message(msg))
            counts[markers] += 1

        def joints(hdr: Any, names: list[str], pos: list[float], vel: list[float] | None = None,
                   eff: list[float] | None = None) -> Any:
            return JointState(header=hdr, name=names, position=np.asarray(pos, float),
                              velocity=np.asarray(vel, float) if vel else z,
                              effort=np.asarray(eff, float) if eff else z)

        def wrench(hdr: Any, torque: float) -> Any:
            return WrenchStamped(header=hdr, wrench=Wrench(force=Vector3(x=0.0, y=0.0, z=0.0),
                                                           torque=Vector3(x=0.0, y=0.0,
                                                                          z=float(torque))))
        for k in range(len(result.t)):
            ns_t = k * dt_ns
            stamp = Time(sec=ns_t // 1_000_000_000, nanosec=ns_t % 1_000_000_000)

            def hdr(frame: str = '', stamp: Any = stamp) -> Any:
                return Header(stamp=stamp, frame_id=frame)
            put('/clock', Clock(clock=stamp), ns_t)
            put(f'{ns}/strain_gauge/raw', wrench(hdr('strain_gauge'), raw[k]), ns_t)
            put(f'{ns}/joint_states', joints(hdr(), ['motor'], [enc[k]]), ns_t)
            put(f'{ns}/ground_truth/joint_states',
                joints(hdr(), ['motor', 'tip'], [theta_m[k], theta_t[k]], [w_m[k], w_t[k]],
                       [g_true[k], 0.0]), ns_t)
            put(f'{ns}/reference', joints(hdr(), ['tip', 'tip_d34'], [ref[k, 0], ref[k, 3]],
                                          [ref[k, 1], ref[k, 4]], [ref[k, 2], 0.0]), ns_t)
            put(f'{ns}/coupling_torque', wrench(hdr('beam_root'), g_meas[k]), ns_t)
            put(f'{ns}/tip/joint_states', joints(hdr(), ['tip'], [tip_est[k]]), ns_t)
            put(f'{ns}/motor_command/stamped',
                joints(hdr(), ['motor'], [], None, [result.requested[0, k]]), ns_t)
            put(f'{ns}/motor_command/applied', Float64(data=float(result.command[0, k])), ns_t)
            put(f'{ns}/motor_command/applied_stamped',
                joints(hdr(), ['motor'], [], None, [result.command[0, k]]), ns_t)
            if k % every == 0:
                put_markers(k, ns_t)
    finally:
        writer.close()
    return counts
