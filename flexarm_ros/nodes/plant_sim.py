"""plant_sim: the simulated arm (any platform and model of flexarm_core).

Publishes ``joint_states`` (joint ``motor``: encoder angle, rad), ``strain_gauge/raw``
(geometry_msgs/WrenchStamped, torque.z = amplifier output in volts), ``ground_truth/
joint_states`` (``motor``, ``tip`` and, for the nonlinear model, ``tip_radius`` in m as the
third position), ``motor_command/applied`` (std_msgs/Float64, V) and
``motor_command/applied_stamped`` (JointState, joint ``motor``, effort = the volts applied over
[t_k, t_k + T), stamped t_k), ``/clock`` and ``run_events`` (latched: the run's start and
every ``~/reset``); subscribes ``motor_command/stamped`` (JointState, joint ``motor``,
effort = V, stamped with the sample it answers: what the controllers publish),
``motor_command`` (std_msgs/Float64, V: manual commands), ``reference`` (the tracking-error
trip) and ``motor_command/deadline`` (the controller's tolerated delay).

Modes: ``lockstep`` publishes sample k and advances only when the command answering it has
arrived (deterministic, as fast as the graph allows); ``realtime`` ticks at the sample time.
In realtime a stamped command drives sample k only while it answers a sample at most
``max_command_age`` samples before k (:class:`flexarm_core.safety.CommandAge`): the last
fresh command is held that long, then 0 V; every sample is counted by cause (fresh, late,
stale, missing, future) on /diagnostics and in the record (``age``).  A manual Float64
command is applied until ``watchdog_timeout`` s without one.  Safety: saturation to +-v_max,
non-finite commands refused and counted (0 V applied), refusal (0 V, error naming the
nodes) while more than one node publishes commands, and the divergence e-stop
(:class:`flexarm_ros.common.EStop`, logged once).  /diagnostics goes WARN while more than
:data:`WARN_FRACTION` of the last second's samples were overruns or driven at 0 V by the
age rule, or the command is saturated for more than :data:`SATURATION_STREAK` s.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace
import time
from typing import Any

from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from flexarm_core.errors import FlexarmError
from flexarm_core.record import RingRecord
from flexarm_core.safety import CommandGuard
from flexarm_core.scenario import load_scenario
from flexarm_core.simulation import BatchPlant
from flexarm_ros.common import (applied_stamped, CommandDeadline, CommandPublisherCheck,
                                declare_value, Diagnostics, EStop, FlexarmNode, read_command,
                                read_joint, realtime_setup, RunEvents, sample_of, SAMPLES_IN,
                                SAMPLES_OUT, set_stamp, spin_node, STAMPED_COMMAND, to_stamp)
from flexarm_ros.graph import intra

MODES = ('lockstep', 'realtime')
WARN_FRACTION = 0.01
"""Share of the last second's samples (overruns, or 0 V by the age rule) that makes WARN."""
SATURATION_STREAK = 0.1
"""Seconds of uninterrupted saturation that make WARN (the trip comes at the limit)."""


class PlantSim(FlexarmNode):
    """Simulated plant node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('plant_sim', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (platform, model, payload, '
                             'sample time, noise); empty = the default scenario',
                             read_only=True)
        self.scenario = load_scenario(path or None)
        sc = self.scenario
        self.payload = declare_value(self, 'payload', float(sc.payload), 'tip payload (kg)',
                                     1e-4, 100.0)
        self.mode = declare_value(self, 'mode', 'lockstep', 'lockstep | realtime (at start)',
                                  read_only=True)
        self.dt = declare_value(self, 'sample_time', float(sc.sample_time), 'sample time (s)',
                                1e-4, 1.0, read_only=True)
        self.duration = declare_value(self, 'duration', float(sc.duration),
                                      'run length (s); 0 = run until stopped', 0.0, 1e6,
                                      read_only=True)
        self.timeout = declare_value(self, 'watchdog_timeout', 0.5,
                                     'wall time without a command before 0 V (s)', 1e-3, 60.0)
        self.noise_std = declare_value(self, 'noise_std', float(sc.noise_std),
                                       'strain-gauge noise as torque (N m)', 0.0, 1e3,
                                       read_only=True)
        self.seed = declare_value(self, 'seed', int(sc.seed or 0), 'noise seed', 0, 2 ** 31,
                                  read_only=True)
        self.record = declare_value(self, 'record_path', '', 'write the run (npz) here at '
                                    'the end; empty = no file (and nothing kept)',
                                    read_only=True)
        self.record_samples = declare_value(
            self, 'record_samples', RECORD_SAMPLES, 'samples the record keeps, the newest '
            '(the memory it takes: 64 bytes a sample, allocated at the start)', 1, 10 ** 8,
            read_only=True)
        self.wait_for = declare_value(self, 'wait_for_subscribers', 1,
                                      'subscribers of joint_states to wait for', 0, 100,
                                      read_only=True)
        self.wait_cmd_subs = declare_value(self, 'wait_for_command_subscribers', 1,
                                           'subscribers of motor_command to wait for (2 '
                                           'with a recorder)', 1, 100, read_only=True)
        self.wait_pubs = declare_value(self, 'wait_for_publishers', 1,
                                       'command publishers (motor_command and '
                                       'motor_command/stamped together) to wait for (2: the '
                                       'two-controller refusal from sample 0)', 1, 10,
                                       read_only=True)
        self.settle = declare_value(self, 'settle_time', 2.0, 'after the handshake, time for '
                                    'the other nodes to discover each other (s)', 0.0, 60.0,
                                    read_only=True)
        self._build()
        plat = self.scenario.platform
        self.events = RunEvents(self)
        self.estop = EStop(self, plat.safety_limits(), self.dt, plat.omega0(self.payload),
                           on_reset=self._on_reset)
        self.deadline = CommandDeadline(self)
        realtime_setup(self, owner=True)
        self.declared()
        rel = SAMPLES_IN
        self.pub_js = intra.publisher(self, JointState, 'joint_states', SAMPLES_OUT)
        self.pub_raw = intra.publisher(self, WrenchStamped, 'strain_gauge/raw', SAMPLES_OUT)
        self.pub_gt = intra.publisher(self, JointState, 'ground_truth/joint_states', SAMPLES_OUT)
        self.pub_clock = intra.publisher(self, Clock, '/clock', SAMPLES_OUT)
        self.diag = Diagnostics(self, 'motor command', self.scenario.platform.name)
        self.pub_applied = intra.publisher(self, Float64, 'motor_command/applied', SAMPLES_OUT)
        self.pub_applied_st = intra.publisher(self, JointState, 'motor_command/applied_stamped',
                                              SAMPLES_OUT)
        self.sub_cmd = intra.subscription(self, Float64, 'motor_command', self._on_cmd, rel)
        self.sub_st = intra.subscription(self, JointState, STAMPED_COMMAND, self._on_stamped,
                                         rel)
        self.sub_ref = intra.subscription(self, JointState, 'reference', self._on_ref, rel)
        self._pub_check = CommandPublisherCheck(self, [self.sub_st, self.sub_cmd], self.guard)
        self._dt_ns = int(round(self.dt * 1e9))
        self._cmd: float | None = None
        self._cmd_sample: int | None = None    # the sample the stamped command answers
        self._stamped = False                   # a stamped command has been received
        self._ref: tuple[int, float] | None = None      # (sample, tip reference)
        self.bad_commands = {'unreadable': 0, 'older than the command held': 0,
                             'for a sample not published yet': 0, 'computed before the reset': 0}
        self._reset_key = ''
        self._overrun_at: deque[int] = deque()      # samples of the last second's overruns
        self._last_cmd_wall = time.monotonic()
        self.k = 0
        # the record (only with record_path): the newest record_samples samples, and the
        # arrival time (monotonic s) of as many commands
        size = self.record_samples if self.record else 1
        self.log = RingRecord(('t', 'theta_m', 'theta_t', 'g_coup', 'command', 'wall',
                               'gauge', 'age'), size)
        self._gauge = 0.0
        self._arrivals = RingRecord(('wall',), size)
        self._pub_wall = 0.0
        self._sent: list[tuple[Any, Any]] = []
        self.retries = 0
        self.overruns = 0           # realtime: ticks woken more than a period late
        self._age = -1              # age of the command applied at this sample (-1: none)
        self._cause = ''            # realtime: the age rule's cause for this sample
        self._saturated_for = 0.0

    def _build(self) -> None:
        sc = self.scenario
        self.plant = sc.build_plant(self.payload)
        self.batch_plant = BatchPlant([self.plant], 1, self.dt)   # the simulator's stepper
        sens = sc.sensors()
        self.sensors = replace(sens, gauge=replace(sens.gauge, noise_std=self.noise_std))
        self.rng = np.random.default_rng(self.seed)
        act = sc.platform.actuator
        self.guard = CommandGuard(act.v_max)
        self.coulomb = act.coulomb * act.nr
        if not hasattr(self, 'x'):
            ref = sc.build_reference()
            self.x = self.plant.initial_state(ref.start)[None, :]
            if sc.initial_deflection:
                self.x = self.plant.initial_state(ref.start,
                                                  ref.start + sc.initial_deflection)[None, :]

    def check(self, params: list[Any]) -> str | None:
        for p in params:
            if p.name == 'payload' and not p.value > 0:
                return f'payload must be > 0 kg, got {p.value}'
            if p.name == 'mode' and p.value not in MODES:
                return f'mode must be one of {", ".join(MODES)}, got {p.value!r}'
        return self.deadline.check(params)

    def apply(self, params: list[Any]) -> None:
        for p in params:
            if p.name == 'payload':
                # the payload-change experiment: same state, new plant from the next sample
                self.payload = float(p.value)
                self.plant = self.scenario.build_plant(self.payload)
                self.batch_plant = BatchPlant([self.plant], 1, self.dt)
            elif p.name == 'watchdog_timeout':
                self.timeout = float(p.value)
        self.estop.apply(params)
        self.deadline.apply(params)

    def _on_reset(self) -> None:
        # from now on only commands computed after the reset (tagged with its key) drive
        self._reset_key = self.events.announce(
            'reset', self.k, self.k * int(round(self.dt * 1e9)) * 1e-9, self.encoder_angle())
        self._cmd, self._cmd_sample = None, None

    def _on_cmd(self, msg: Float64) -> None:
        """A manual command (Float64): applied until the watchdog."""
        self._cmd = float(msg.data)
        self._cmd_sample = None
        self._last_cmd_wall = time.monotonic()
        if self.record:
            self._arrivals.append(self._last_cmd_wall)

    def _on_stamped(self, msg: JointState) -> None:
        """A controller's command, stamped with the sample it answers."""
        j, v, cause = read_command(msg, self._dt_ns)
        if cause:
            self.bad_commands['unreadable'] += 1
            return
        if j > self.k:
            self.bad_commands['for a sample not published yet'] += 1
            return
        if self._reset_key and msg.header.frame_id != self._reset_key:
            self.bad_commands['computed before the reset'] += 1
            return
        if self._stamped and self._cmd_sample is not None and j < self._cmd_sample:
            self.bad_commands['older than the command held'] += 1
            return
        self._stamped = True
        self._cmd, self._cmd_sample = v, j       # non-finite: the guard refuses it (0 V)
        self._last_cmd_wall = time.monotonic()
        if self.record:
            self._arrivals.append(self._last_cmd_wall)

    def _on_ref(self, msg: JointState) -> None:
        r, cause = read_joint(msg, 'tip')
        if not cause:
            self._ref = (sample_of(msg.header.stamp, self._dt_ns), r)

    def reference_now(self) -> float | None:
        """The tip reference of a recent sample (within 50), for the tracking trip."""
        if self._ref is None or abs(self.k - self._ref[0]) > 50:
            return None
        return self._ref[1]

    def encoder_angle(self) -> float:
        """The encoder's angle of the arm's present state (rad): no noise is drawn for it."""
        y = self.batch_plant.output(self.x, np.zeros((1, 2)))
        return float(self.sensors.encoder.measure(y[:, 0])[0])

    # --- one sample -------------------------------------------------------------------
    def publish_sample(self) -> None:
        """Publish /clock and the sensor messages of sample k."""
        t = (self.k * int(round(self.dt * 1e9))) * 1e-9
        u0 = np.zeros((1, 2))
        y = self.batch_plant.output(self.x, u0)
        self._y = y
        self._pub_wall = time.monotonic()
        theta_m, raw_v, _ = self.sensors.sample(y, 2, self.rng)   # as flexarm simulate does
        # the longest chain first: raw gauge -> strain estimator -> controller
        w = WrenchStamped()
        set_stamp(w.header, t)
        w.header.frame_id = 'strain_gauge'
        w.wrench.torque.z = self._gauge = float(raw_v[0])
        self.pub_raw.publish(w)
        self._sent = [(self.pub_raw, w)]
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = to_stamp(t)
        self.pub_clock.publish(clock)               # -> trajectory_server -> controller
        self._sent.append((self.pub_clock, clock))
        js = JointState()
        set_stamp(js.header, t)
        js.name = ['motor']
        js.position = [float(theta_m[0])]
        self.pub_js.publish(js)
        self._sent.append((self.pub_js, js))
        if self.pub_gt.get_subscription_count() == 0:
            return                     # ground truth only for those who listen
        gt = JointState()
        set_stamp(gt.header, t)
        gt.name = ['motor', 'tip'] + (['tip_radius'] if y.shape[1] > 5 and
                                      'rho_t' in self.plant.output_names else [])
        gt.position = [float(y[0, 0]), float(y[0, 1])] + (
            [float(y[0, self.plant.output_names.index('rho_t')])] if len(gt.name) > 2 else [])
        gt.velocity = [float(y[0, 3]), float(y[0, 4])] + ([0.0] if len(gt.name) > 2 else [])
        gt.effort = [float(y[0, 2]), 0.0] + ([0.0] if len(gt.name) > 2 else [])
        self.pub_gt.publish(gt)
        self._sent.append((self.pub_gt, gt))

    def resend(self) -> None:
        """Publish the messages of this sample again.

        Publish the same messages of this sample again (the lockstep start: a node whose
        endpoints had not matched yet gets sample 0; the others answer it idempotently).
        """
        self.retries += 1
        for pub, msg in self._sent:
            pub.publish(msg)

    def advance(self, command: float | None) -> float:
        """Apply the guarded command over one sample; returns the applied voltage."""
        y = self._y[0]
        saturated = command is not None and abs(command) > self.guard.v_max
        self._saturated_for = self._saturated_for + self.dt if saturated else 0.0
        if self.estop.update(float(y[0]), float(y[0] - y[1]), saturated, self.reference_now()):
            v = 0.0                   # tripped: 0 V until ~/reset
        elif self._pub_check.refused():
            v = 0.0
        else:
            v = self.guard.apply(command)
        u = np.array([[v, 0.0]])
        if self.coulomb:
            u[0, 1] = -self.coulomb * np.sign(self._y[0, 3])
        self.x = self.batch_plant.step(self.x, u)
        t = (self.k * int(round(self.dt * 1e9))) * 1e-9
        if self._cause:
            self.deadline.rule.record(self._cause, self._age)
            self._cause = ''
        if self.record:
            self.log.append(t, self._y[0, 0], self._y[0, 1], self._y[0, 2], v, self._pub_wall,
                            self._gauge, self._age)
        if self.pub_applied.get_subscription_count():
            applied = Float64()
            applied.data = v
            self.pub_applied.publish(applied)
        if self.pub_applied_st.get_subscription_count():
            self.pub_applied_st.publish(applied_stamped(t, v))
        self.k += 1
        return v

    def answered(self) -> bool:
        """Lockstep: the command answering sample k (or a manual one) has arrived."""
        return self._cmd is not None and (self._cmd_sample is None or
                                          self._cmd_sample >= self.k)

    def drive(self) -> float | None:
        """Realtime: the command for this sample by the age rule (None: 0 V).

        The cause is counted by :meth:`advance` together with the sample it drives.
        """
        rule = self.deadline.rule
        if self._stamped and self._cmd_sample is not None:
            self._cause = rule.classify(self.k, self._cmd_sample)
            ok = self._cause in ('fresh', 'late')
            self._age = self.k - self._cmd_sample if ok else -1
            return self._cmd if ok else None
        self._age = -1
        if self._stamped or self._cmd is None:
            self._cause = 'missing'                  # no command: counted missing
            return None
        if time.monotonic() - self._last_cmd_wall > self.timeout:
            self.guard.watchdog_fault(self.timeout)
            return None
        return self._cmd

    def diagnose(self, force: bool = False) -> None:
        """The safety state on /diagnostics: on change, and once a second."""
        g, trip = self.guard, self.estop.monitor.tripped
        recent = self._overrun_at
        while recent and recent[0] <= self.k - int(round(1.0 / self.dt)):
            recent.popleft()
        overrun_share = len(recent) * self.dt
        level, message = ('error' if trip else g.level), (trip or g.fault)
        age = self.deadline.rule
        if level == 'ok':
            # the message names the condition, the figures are in the values: a WARN is
            # published on its change and once a second, not at every sample's new figure
            if age.bad_fraction() > WARN_FRACTION:
                level, message = 'warn', (f'over {100 * WARN_FRACTION:g} % of the last samples '
                                          'without a fresh command (0 V)')
            elif overrun_share > WARN_FRACTION:
                level, message = 'warn', (f'over {100 * WARN_FRACTION:g} % of the last second '
                                          'overran')
            elif self._saturated_for > SATURATION_STREAK:
                level, message = 'warn', f'command saturated over {SATURATION_STREAK:g} s'

        def values() -> dict[str, Any]:
            return {**g.counters(), 'overruns': self.overruns, 'sample': self.k,
                    'share without a fresh command': round(age.bad_fraction(), 6),
                    'share of the last second overran': round(overrun_share, 6),
                    'saturated for (s)': round(self._saturated_for, 6),
                    'divergence_trips': self.estop.monitor.trips,
                    'max_command_age': self.deadline.limit,
                    'command delay tolerated': self.deadline.tolerated_text,
                    **{f'commands {c}': n for c, n in self.deadline.rule.counts.items()},
                    **{f'commands {c}': n for c, n in self.bad_commands.items()},
                    'oldest command applied': self.deadline.rule.oldest_applied}
        self.diag.update(level, message, values, force)

    def refuse_a_second_plant(self) -> None:
        """One plant per namespace: another publisher of ``joint_states`` ends this start.

        Raises :class:`flexarm_core.errors.FlexarmError` (the node exits 2) naming the
        other publishers, before this plant has announced a run or published a sample.
        """
        topic = self.pub_js.topic_name
        if self.count_publishers(topic) <= 1:
            return
        others = sorted(f'{p.node_namespace.rstrip("/")}/{p.node_name}'
                        for p in self.get_publishers_info_by_topic(topic))
        raise FlexarmError(f'{topic} already has a publisher besides this plant '
                           f'({", ".join(others)}): one plant or bridge per namespace, '
                           'start refused')

    def start_conditions(self) -> list[str]:
        """What the start still waits for (empty: go).

        Raises :class:`flexarm_core.errors.FlexarmError` where the start is refused: a
        second plant, a ``max_command_age`` above the controller's tolerated delay.
        """
        self.refuse_a_second_plant()
        why = self.deadline.start_refusal()
        if why:
            raise FlexarmError(why)
        out = []
        cmd_topic = self.sub_cmd.topic_name
        if self.sub_cmd.get_publisher_count() + self.sub_st.get_publisher_count() < \
                self.wait_pubs:
            out.append(f'{self.wait_pubs} matched publisher(s) of {cmd_topic} or '
                       f'{self.sub_st.topic_name}')
        if self.pub_js.get_subscription_count() < self.wait_for:
            out.append(f'{self.wait_for} subscribers of {self.pub_js.topic_name} '
                       f'({self.pub_js.get_subscription_count()} matched)')
        n_cmd = max(self.count_subscribers(cmd_topic),
                    self.count_subscribers(self.sub_st.topic_name))
        if n_cmd < self.wait_cmd_subs:
            out.append(f'{self.wait_cmd_subs} subscribers of {self.sub_st.topic_name}')
        for pub in (self.pub_js, self.pub_raw, self.pub_gt, self.pub_clock, self.pub_applied,
                    self.pub_applied_st, self.diag.pub):
            known, matched = self.count_subscribers(pub.topic_name), pub.get_subscription_count()
            if matched < known:
                out.append(f'{pub.topic_name}: {matched} of {known} subscribers matched')
        return out

    def close(self) -> None:
        """Write the record file, if asked."""
        if self.record:
            np.savez(self.record, **self.log.arrays(), record_dropped=self.log.dropped,
                     **{f'guard_{k}': v for k, v in self.guard.counters().items()},
                     start_retries=self.retries, overruns=self.overruns,
                     max_command_age=self.deadline.limit,
                     **{f'commands_{c}': n for c, n in self.deadline.rule.counts.items()},
                     divergence_trips=self.estop.monitor.trips,
                     command_wall=self._arrivals.arrays()['wall'])


RECORD_SAMPLES = 1_800_000
"""Samples a record keeps by default: an hour at 500 Hz (115 MB for the 8 channels)."""
START_RETRY = 0.5
"""Lockstep: seconds without an answer to sample 0 before it is published again."""
START_RETRIES = 20
"""Lockstep: copies of sample 0 before the watchdog rule (0 V) applies to it too."""
START_DRAIN = 0.3
"""Lockstep: after a repeated sample 0 is answered, seconds to let late answers arrive."""


def run_loop(node: PlantSim, executor: Any) -> None:
    """The plant's run: the start handshake, then lockstep or realtime samples.

    ``executor`` spins the plant and whatever runs beside it in the process (a container's
    nodes); returns when the run's ``duration`` is over or on shutdown.
    """
    n_steps = int(round(node.duration / node.dt)) + 1 if node.duration > 0 else None
    # handshake (both modes): a command publisher (a controller offers one only once its
    # inputs are matched), the sensor subscribers asked for, and every subscriber the graph
    # knows of matched to this node's writers; otherwise the first samples would be lost
    # (in realtime the watchdog covers later gaps)
    last_note = time.monotonic()
    while rclpy.ok():
        waiting = node.start_conditions()
        if not waiting:
            break
        if time.monotonic() - last_note > 5.0:
            node.get_logger().info('waiting for ' + '; '.join(waiting))
            last_note = time.monotonic()
        executor.spin_once(timeout_sec=0.05)
    # other pairs of participants (controller - trajectory_server, ...) match on their own;
    # a short settle covers the writer side of those matches
    end = time.monotonic() + (node.settle if node.wait_cmd_subs <= 1 else max(node.settle, 3.0))
    while rclpy.ok() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    node.refuse_a_second_plant()
    why = node.deadline.start_refusal()
    if why:
        raise FlexarmError(why)
    node.events.announce('start', 0, 0.0, node.encoder_angle())
    if node.mode == 'lockstep':
        while rclpy.ok() and (n_steps is None or node.k < n_steps):
            node._cmd = None
            node.publish_sample()
            start = time.monotonic()
            while not node.answered() and rclpy.ok():
                executor.spin_once(timeout_sec=0.01)
                waited = time.monotonic() - start
                if node.k == 0 and waited > START_RETRY and node.retries < START_RETRIES:
                    # no answer to sample 0: some pair of nodes had not matched yet
                    node.get_logger().info(f'no answer to sample 0 after {waited:.1f} s: '
                                           'publishing it again')
                    node.resend()
                    start = time.monotonic()
                elif waited >= node.timeout and (node.k > 0 or
                                                 node.retries >= START_RETRIES):
                    break
            if node.answered() and node.k == 0 and node.retries:
                # an answer to an earlier copy may still be on its way: let it arrive
                first, end = node._cmd, time.monotonic() + START_DRAIN
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.01)
                node._cmd = first
            if not node.answered():
                node._cmd = None
                node.guard.watchdog_fault(node.timeout)
                node.get_logger().warn(f'no command within {node.timeout:g} s at sample '
                                       f'{node.k}: applying 0 V', throttle_duration_sec=1.0)
                node.diagnose()
            node._age = 0 if node._cmd is not None else -1
            node.advance(node._cmd)
            node.diagnose()
        node.diagnose(force=True)
        return
    period = node.dt
    nxt = time.monotonic()
    while rclpy.ok() and (n_steps is None or node.k < n_steps):
        node.publish_sample()
        nxt += period
        while True:
            left = nxt - time.monotonic()
            if left <= 0:
                break
            executor.spin_once(timeout_sec=left)
        late = time.monotonic() - nxt
        if late > period:
            # woken more than a period late (a stall of this process or of the machine):
            # the lost ticks are skipped, as a ROS timer does, rather than published in a
            # burst that no graph could answer in time
            node.overruns += 1
            node._overrun_at.append(node.k)
            nxt += period * int(late / period)
        node.advance(node.drive())
        node.diagnose()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``plant_sim``."""
    return spin_node(PlantSim, args, run_loop)
