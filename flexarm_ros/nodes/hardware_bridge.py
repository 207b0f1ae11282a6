"""hardware_bridge: the real rig (or ``flexarm rig-emulator``) behind the flexarm topics.

Reads SAMPLE frames of :mod:`flexarm_core.rig` from a byte stream (``port``: a serial device
path such as ``/dev/ttyUSB0``, a pty, or ``tcp://host:port``) and publishes, stamped with the
rig's sample time k T, ``joint_states`` (joint ``motor``, counts x ``encoder_resolution``),
``strain_gauge/raw`` (torque.z = amplifier volts), ``/clock`` and, from the volts each
SAMPLE frame reports the rig held over the interval before it, ``motor_command/applied_stamped``
(joint ``motor``, effort = volts over [t_k, t_k + T), stamped t_k: what drove the arm, by the
rig's clock); ``motor_command/stamped`` (the controllers' commands, JointState effort = V,
stamped with the sample they answer) and ``motor_command`` (Float64 V, manual) are answered
with a COMMAND frame for the newest sample (published as sent on ``motor_command/applied``).
A stamped command is sent only while it answers a sample at most ``max_command_age``
samples before the rig's newest, and a command in force that grows older than that is
replaced by 0 V at the next SAMPLE frame (:class:`flexarm_core.safety.CommandAge`, counted
per cause on /diagnostics).  Safety as in ``plant_sim``
(:class:`flexarm_core.safety.CommandGuard`): saturation, non-finite commands never sent
(0 V, counted), 0 V while two nodes publish ``motor_command``, and a watchdog that sends 0 V
when no command came within ``watchdog_timeout``; faults and link errors on
``/diagnostics``.  The rig's physical constants are read-only parameters.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from flexarm_core.errors import ConfigError
from flexarm_core.rig.protocol import encode_command, FrameDecoder, MICROVOLT, Sample, SeqTracker
from flexarm_core.safety import CommandGuard
from flexarm_core.scenario import load_scenario
from flexarm_ros.common import (applied_stamped, CommandDeadline, CommandPublisherCheck,
                                declare_value, Diagnostics, EStop, FlexarmNode, read_command,
                                read_joint, realtime_setup, RunEvents, sample_of, SAMPLES_IN,
                                SAMPLES_OUT, set_stamp, spin_node, STAMPED_COMMAND, steady_timer,
                                to_stamp)


def open_stream(port: str, baud: int) -> Any:
    """The rig's byte stream, through pyserial.

    ``port``: a serial device or pty path, any pyserial URL, or ``tcp://host:port``
    (pyserial's ``socket://``, with Nagle's delay off).
    """
    import serial
    url = 'socket://' + port[len('tcp://'):] if port.startswith('tcp://') else port
    try:
        stream = serial.serial_for_url(url, baudrate=baud, timeout=0.1, write_timeout=1.0)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise ConfigError(f'cannot open the rig link {port!r}: {exc}', None, 'port') from exc
    sock = getattr(stream, '_socket', None)          # one small frame per sample each way
    if sock is not None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    stream.reset_input_buffer()          # frames the rig sent before we listened are stale
    return stream


class HardwareBridge(FlexarmNode):
    """The rig behind topics; its safety is the plant's."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('hardware_bridge', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML: the rig platform '
                             '(encoder, gauge, command range, sample time)', read_only=True)
        sc = load_scenario(path or None)
        plat = sc.platform
        self.port = declare_value(self, 'port', 'tcp://127.0.0.1:5600', 'serial device path, '
                                  'pty or tcp://host:port of the rig', read_only=True)
        self.baud = declare_value(self, 'baud', 921600, 'serial baud rate', 9600, 4000000,
                                  read_only=True)
        self.dt = declare_value(self, 'sample_time', float(sc.sample_time),
                                'rig sample time (s)', 1e-4, 1.0, read_only=True)
        self.resolution = declare_value(self, 'encoder_resolution',
                                        float(plat.sensors.encoder_resolution),
                                        'rad per encoder count (link side)', 1e-9, 1.0,
                                        read_only=True)
        self.v_max = declare_value(self, 'v_max', float(plat.actuator.v_max),
                                   'motor command range +-v_max (V)', 1e-3, 1e3,
                                   read_only=True)
        self.timeout = declare_value(self, 'watchdog_timeout', 0.05,
                                     'wall time without a command before 0 V (s)', 1e-3, 60.0)
        self.events = RunEvents(self)
        self.estop = EStop(self, plat.safety_limits(), self.dt, plat.omega0(sc.payload),
                           on_reset=self._on_reset)
        self.deadline = CommandDeadline(self)
        realtime_setup(self, owner=True)
        cal = sc.sensors().calibration
        self._gain, self._offset = float(cal.gain), float(cal.offset)
        self._stiffness = float(plat.link.stiffness)
        self._saturated = False          # the last command was beyond v_max
        self.declared()
        self.guard = CommandGuard(self.v_max)
        self.decoder = FrameDecoder()
        self.seqs = SeqTracker()
        rel = SAMPLES_IN
        self.pub_js = self.create_publisher(JointState, 'joint_states', SAMPLES_OUT)
        self.pub_raw = self.create_publisher(WrenchStamped, 'strain_gauge/raw', SAMPLES_OUT)
        self.pub_clock = self.create_publisher(Clock, '/clock', SAMPLES_OUT)
        self.pub_applied = self.create_publisher(Float64, 'motor_command/applied', SAMPLES_OUT)
        self.pub_applied_st = self.create_publisher(JointState, 'motor_command/applied_stamped',
                                                    SAMPLES_OUT)
        self.diag = Diagnostics(self, 'rig link', self.port)
        self._lost_reported = 0
        self.sub_cmd = self.create_subscription(Float64, 'motor_command', self._on_cmd, rel)
        self.sub_st = self.create_subscription(JointState, STAMPED_COMMAND, self._on_stamped,
                                               rel)
        self.create_subscription(JointState, 'reference', self._on_ref, rel)
        self._pub_check = CommandPublisherCheck(self, [self.sub_st, self.sub_cmd], self.guard)
        self._dt_ns = int(round(self.dt * 1e9))
        self._sent_j: int | None = None     # the sample the stamped command in force answers
        self._sent_v = 0.0
        self._ref: tuple[int, float] | None = None
        self.bad_commands = {'unreadable': 0, 'stale on arrival': 0,
                             'for a sample not published yet': 0, 'older than the one sent': 0,
                             'computed before the reset': 0}
        self._reset_key = ''
        self._started = False
        # RLock: the trip check and the frame it decides go out together (_send locks too)
        self.lock = threading.RLock()
        self.seq = 0
        self._position = 0.0                    # the newest sample's encoder angle (rad)
        self.samples = 0
        self.backlog_skipped = 0         # samples read in a backlog: checked, not published
        self.trip_sample = -1        # the rig's sample counter at the last divergence trip
        self.link_fault = ''
        self.last_cmd_wall = time.monotonic()
        self.stream = open_stream(self.port, self.baud)
        self.running = True
        # the reader thread and the executor share the GIL: hand it over within 0.5 ms
        # (the default 5 ms is 2.5 samples), or commands queue behind rig frames
        import sys
        sys.setswitchinterval(5e-4)
        self.reader = threading.Thread(target=self._read_loop, daemon=True)
        self.reader.start()
        steady_timer(self, self.timeout / 2.0, self._watchdog)
        steady_timer(self, 0.1, self._diagnose)    # on change within 0.1 s, else 1 Hz
        self.get_logger().info(f'rig on {self.port}')

    def check(self, params: list[Any]) -> str | None:
        return self.deadline.check(params)

    def apply(self, params: list[Any]) -> None:
        for p in params:
            if p.name == 'watchdog_timeout':
                self.timeout = float(p.value)
        self.estop.apply(params)
        self.deadline.apply(params)

    # --- rig -> topics ----------------------------------------------------------------
    def _read_loop(self) -> None:
        import serial
        while self.running:
            try:
                chunk = self.stream.read(1)           # blocks up to the 0.1 s timeout
                if chunk:
                    chunk += self.stream.read(self.stream.in_waiting)
            except (serial.SerialException, OSError) as exc:
                if self.running:
                    self.link_fault = f'rig closed the link ({exc})'
                break
            if not chunk:
                continue
            samples = [f for f in self.decoder.feed(chunk) if isinstance(f, Sample)]
            try:
                # a backlog (this process was slow to read): every sample goes through the
                # safety checks, only the newest to the graph, which then answers the rig's
                # present and not its past (the commands would arrive too old to apply)
                for frame in samples[:-1]:
                    self._publish(frame, to_graph=False)
                    self.backlog_skipped += 1
                if samples:
                    self._publish(samples[-1])
            except Exception:
                if self.context.ok():
                    raise
                break                        # shut down meanwhile: the topics are gone
        self.running = False

    def _publish(self, s: Sample, to_graph: bool = True) -> None:
        t = s.seq * self.dt
        with self.lock:
            self.seq = s.seq
            self._position = s.encoder * self.resolution
        if not self._started:
            self._started = True
            self.events.announce('start', s.seq, t, s.encoder * self.resolution)
        was = self.estop.monitor.tripped
        deflection = (s.gauge_uv * MICROVOLT - self._offset) / self._gain / self._stiffness
        ref = self._ref[1] if self._ref is not None and abs(self._ref[0] - s.seq) <= 50 \
            else None
        with self.lock:               # no command checked before the trip goes out after it
            tripped_now = self.estop.update(s.encoder * self.resolution, deflection,
                                            self._saturated, ref) and not was
            if tripped_now:
                self.trip_sample = s.seq
                self._send(0.0)
        if not tripped_now and self._sent_j is not None:
            # the stamped command in force drove the interval before this sample: past the
            # age limit it is replaced by 0 V now
            if not self.deadline.rule.decide(s.seq - 1, self._sent_j) and self._sent_v != 0.0:
                self._send(0.0)
                self._sent_v = 0.0
        self.samples += 1
        if self.seqs.update(s.seq):
            self.get_logger().warn(f'{self.seqs.lost} rig samples lost so far',
                                   throttle_duration_sec=1.0)
        if not to_graph:
            return
        w = WrenchStamped()
        set_stamp(w.header, t)
        w.header.frame_id = 'strain_gauge'
        w.wrench.torque.z = s.gauge_uv * MICROVOLT
        self.pub_raw.publish(w)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = to_stamp(t)
        self.pub_clock.publish(clock)
        js = JointState()
        set_stamp(js.header, t)
        js.name = ['motor']
        js.position = [s.encoder * self.resolution]
        self.pub_js.publish(js)
        if s.seq > 0 and self.pub_applied_st.get_subscription_count():
            # the rig's volts over the interval before this sample (built only when observed)
            self.pub_applied_st.publish(applied_stamped((s.seq - 1) * self.dt, s.applied))

    # --- topics -> rig ----------------------------------------------------------------
    def _send(self, volts: float, answers: int | None = None) -> None:
        """A COMMAND frame: ``volts`` answering sample ``answers`` (default the newest).

        The rig applies it only while it answers a sample at most its own age limit before
        the present one (the firmware's rule, by the rig's own counter).
        """
        with self.lock:
            frame = encode_command(self.seq if answers is None else answers, volts)
            try:
                self.stream.write(frame)
            except Exception as exc:        # SerialException, OSError, a closed port

                self.link_fault = f'link error: {exc}'
        # (at shutdown the 0 V frame still goes to the rig; the topic is gone with the context)
        if self.context.ok() and self.pub_applied.get_subscription_count():
            msg = Float64()
            msg.data = volts
            self.pub_applied.publish(msg)

    def _on_reset(self) -> None:
        # from now on only commands computed after the reset (tagged with its key) are sent
        self._reset_key = self.events.announce('reset', self.seq, self.seq * self.dt,
                                               self._position)
        self._sent_j = None

    def _on_ref(self, msg: JointState) -> None:
        r, cause = read_joint(msg, 'tip')
        if not cause:
            self._ref = (sample_of(msg.header.stamp, self._dt_ns), r)

    def _on_stamped(self, msg: JointState) -> None:
        j, v, cause = read_command(msg, self._dt_ns)
        if cause:
            self.bad_commands['unreadable'] += 1
            return
        with self.lock:
            seq = self.seq
        if j > seq:
            self.bad_commands['for a sample not published yet'] += 1
            return
        if self._reset_key and msg.header.frame_id != self._reset_key:
            self.bad_commands['computed before the reset'] += 1
            return
        if self._sent_j is not None and j < self._sent_j:
            self.bad_commands['older than the one sent'] += 1
            return
        if seq - j > self.deadline.limit:
            self.bad_commands['stale on arrival'] += 1      # never sent
            return
        self._sent_j = j
        self.last_cmd_wall = time.monotonic()
        with self.lock:               # the trip check and the frame together (see _publish)
            if self.estop.monitor.tripped or self._pub_check.refused():
                self._saturated = False
                self._sent_v = 0.0
                self._send(0.0)
                return
            self._saturated = abs(v) > self.v_max      # NaN: False (refused: 0 V)
            self._sent_v = self.guard.apply(v)
            self._send(self._sent_v, answers=j)

    def _on_cmd(self, msg: Float64) -> None:
        self._sent_j = None
        self.last_cmd_wall = time.monotonic()
        if self.estop.monitor.tripped or self._pub_check.refused():
            self._saturated = False
            self._send(0.0)
            return
        cmd = float(msg.data)
        self._saturated = abs(cmd) > self.v_max      # NaN: False (refused: 0 V)
        self._send(self.guard.apply(cmd))

    def _watchdog(self) -> None:
        if time.monotonic() - self.last_cmd_wall > self.timeout and self.samples:
            self.guard.watchdog_fault(self.timeout)
            self.get_logger().warn(f'no command within {self.timeout:g} s: sending 0 V',
                                   throttle_duration_sec=1.0)
            self._saturated = False
            self._send(0.0)

    def _diagnose(self) -> None:
        g = self.guard
        lost = self.seqs.lost - self._lost_reported
        age = self.deadline.rule
        if self.estop.monitor.tripped:
            level, message = 'error', self.estop.monitor.tripped
        elif self.link_fault:
            level, message = 'error', self.link_fault
        elif g.fault:
            level, message = g.level, g.fault
        elif lost:
            level, message = 'warn', 'rig samples lost'
        elif age.bad_fraction() > 0.01:
            level, message = 'warn', (f'{100 * age.bad_fraction():.3g} % of the last samples '
                                      'without a fresh command (0 V)')
        else:
            level, message = 'ok', ''

        def values() -> dict[str, Any]:
            return {**g.counters(), **self.decoder.counters(), 'samples': self.samples,
                    'samples_lost': self.seqs.lost,
                    'samples read late, not published (backlog)': self.backlog_skipped,
                    'samples_out_of_order': self.seqs.out_of_order,
                    'divergence_trips': self.estop.monitor.trips,
                    'trip_sample': self.trip_sample, 'max_command_age': self.deadline.limit,
                    'command delay tolerated': self.deadline.tolerated_text,
                    **{f'commands {c}': n for c, n in age.counts.items()},
                    **{f'commands {c}': n for c, n in self.bad_commands.items()}}
        if self.diag.update(level, message, values):
            self._lost_reported = self.seqs.lost

    def close(self) -> None:
        """Send 0 V and close the link."""
        if self.samples:
            self._send(0.0)
        self.running = False
        self.reader.join(1.0)
        try:
            self.stream.close()
        except Exception:            # already gone with the peer
            pass


def main(args: list[str] | None = None) -> int:
    """Entry point of ``hardware_bridge``."""
    return spin_node(HardwareBridge, args)
