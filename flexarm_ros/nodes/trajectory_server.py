"""trajectory_server: plans the chapter 3 trajectory and publishes the reference.

On every ``/clock`` tick it publishes ``reference`` (sensor_msgs/JointState, stamp = the
tick): joint ``tip`` with position, velocity and effort = theta, theta', theta'' (rad, rad/s,
rad/s^2) and joint ``tip_d34`` with position = theta''' (rad/s^3), velocity = theta''''
(rad/s^4), the analytic derivatives the inversion and the split robust loop need.

No motion without a goal: a server that starts (or restarts) holds the motor angle of the
first ``joint_states`` it receives (until then it publishes nothing and the plant's
watchdog holds 0 V); ``play_scenario: true`` plays the scenario's reference instead
(lockstep runs, the demo).  A goal (std_msgs/Float64 target angle on ``goal``) is planned in
its callback with the parameters ``t_f``, ``alpha``, ``delta`` (rad/s^2, rad/s^4; 0 = use
``rule``) and ``rule`` (0.3-0.5 s: the reference pauses that long, the plant's watchdog
holding 0 V; planning off the sample path is not done yet); the move starts at the first
sample at which the current motion has ended, from where it ended (the rest-to-rest
family of section 3.3 joins smoothly there); a newer goal
supersedes a planned move that has not started.  The answer, ``accepted: ...`` or
``refused: <the violated constraint>``, goes on ``reference/status`` (std_msgs/String) once
planned.  With ``inversion`` = beam | system the message also carries joint ``motor``: the
inverted motor reference (3.6)/(3.8) for the scenario's payload and ``a``.
"""

from __future__ import annotations

from typing import Any

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from flexarm_core.errors import FlexarmError
from flexarm_core.inversion import invert
from flexarm_core.reference import Step
from flexarm_core.safety import HoldLast, INPUT_BOUND
from flexarm_core.scenario import load_scenario
from flexarm_core.trajectory import design_move, PolynomialTrajectory, RULES
from flexarm_ros import intra
from flexarm_ros.common import (declare_value, FlexarmNode, read_joint, SAMPLES_IN, SAMPLES_OUT,
                                set_stamp, spin_node, stamp_ns)

NS = 1e-9
INVERSIONS = ('none', 'beam', 'system')


def reference_message(derivs: Any, t: float) -> JointState:
    """JointState carrying position..snap of the tip reference."""
    msg = JointState()
    set_stamp(msg.header, t)
    msg.name = ['tip', 'tip_d34']
    msg.position = [float(derivs[0]), float(derivs[3])]
    msg.velocity = [float(derivs[1]), float(derivs[4])]
    msg.effort = [float(derivs[2]), 0.0]
    return msg


def derivatives_from_message(msg: JointState) -> tuple[list[float], str]:
    """Inverse of :func:`reference_message`, with the reason when it cannot be read.

    Returns ``([theta, theta', theta'', theta''', theta''''], '')``, or ``([], cause)`` for a
    message without joint ``tip`` or with arrays of unequal length.
    """
    names = msg.name
    if 'tip' not in names:
        return [], "no joint 'tip'"
    n = len(names)
    if len(msg.position) != n or len(msg.velocity) not in (0, n) or \
            len(msg.effort) not in (0, n) or names.count('tip') > 1:
        return [], (f'{n} names but {len(msg.position)} positions, {len(msg.velocity)} '
                    f'velocities, {len(msg.effort)} efforts')
    i = names.index('tip')
    out = [msg.position[i], msg.velocity[i] if msg.velocity else 0.0,
           msg.effort[i] if msg.effort else 0.0, 0.0, 0.0]
    if 'tip_d34' in names:
        j = names.index('tip_d34')
        out[3] = msg.position[j]
        out[4] = msg.velocity[j] if msg.velocity else 0.0
    return [float(x) for x in out], ''


class TrajectoryServer(FlexarmNode):
    """Reference generator node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('trajectory_server', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (platform limits; its '
                             'reference with play_scenario)', read_only=True)
        self.scenario = load_scenario(path or None)
        self.play = declare_value(self, 'play_scenario', False, "true: play the scenario's "
                                  'reference from t = 0 (lockstep runs, the demo); false: hold '
                                  'the arm where it is until a goal', read_only=True)
        self.t_f = declare_value(self, 't_f', 1.0, 'duration of a planned move (s)', 1e-3,
                                 1e3)
        self.alpha = declare_value(self, 'alpha', 0.0, 'alphaM (rad/s^2); 0 = use rule', 0.0,
                                   1e4)
        self.delta = declare_value(self, 'delta', 0.0, 'deltaM (rad/s^4); 0 = use rule', 0.0,
                                   1e8)
        self.rule = declare_value(self, 'rule', 'max-accel', f'design rule: {", ".join(RULES)}')
        self.vt = declare_value(self, 'vt', 0.0, 'command budget (V); 0 = 60 %% of range', 0.0,
                                1e3)
        self.inversion = declare_value(self, 'inversion', 'none', 'none | beam | system: also '
                                       'publish the inverted motor reference (joint motor)')
        self.a = declare_value(self, 'a', 0.02, 'motor-loop time constant of (3.8) (s)', 1e-5,
                               1.0)
        self.declared()
        # no motion without a goal: unless asked to play the scenario, hold the position
        # the encoder reports first (None until then: no reference, the plant holds 0 V)
        self.reference: Any = self.scenario.build_reference() if self.play else None
        self._next: tuple[Any, str] | None = None      # a planned move waiting for rest
        rel = SAMPLES_IN
        self.pub = intra.publisher(self, JointState, 'reference', SAMPLES_OUT)
        self.pub_status = self.create_publisher(String, 'reference/status', 10)
        self._js = None if self.play else self.create_subscription(
            JointState, 'joint_states', self._on_js, rel)
        intra.subscription(self, Clock, '/clock', self._on_clock, rel)
        self.create_subscription(Float64, 'goal', self._on_goal, 10)
        self._now = 0.0

    def check(self, params: list[Any]) -> str | None:
        for p in params:
            if p.name == 'rule' and p.value not in RULES:
                return f'rule must be one of {", ".join(RULES)}, got {p.value!r}'
            if p.name == 'inversion' and p.value not in INVERSIONS:
                return f'inversion must be one of {", ".join(INVERSIONS)}, got {p.value!r}'
        return None

    def _on_js(self, msg: JointState) -> None:
        m, cause = read_joint(msg, 'motor')
        if cause or not HoldLast().good(m) or self.reference is not None:
            return
        self.reference = Step(m, m, 0.0)             # hold here
        self.get_logger().info(f'holding the arm at {m:.6g} rad until a goal')
        self.destroy_subscription(self._js)          # one message was all it needed
        self._js = None

    def _on_clock(self, msg: Clock) -> None:
        t = stamp_ns(msg.clock) * NS
        self._now = t
        if self.reference is None:
            return
        if self._next is not None and t >= self.reference.end_time:
            build, text = self._next
            self._next = None
            self.reference = build(t)                # the move starts at this sample
            self.get_logger().info(f'{text}: starting at {t:.6g} s')
        d = self.reference.derivatives(t)
        msg = reference_message(d, t)
        inv = self.get_parameter('inversion').value
        if inv != 'none':
            w0 = self.scenario.platform.omega0(self.scenario.payload)
            msg.name.append('motor')
            msg.position.append(float(invert(d, inv, w0, self.get_parameter('a').value)))
            msg.velocity.append(0.0)
            msg.effort.append(0.0)
        self.pub.publish(msg)

    def _on_goal(self, msg: Float64) -> None:
        """Plan a goal: design it now, start it when the current motion ends."""
        target = float(msg.data)
        if not HoldLast().good(target):
            self._answer(f'refused: goal must be a finite angle within +-{INPUT_BOUND:g} '
                         f'rad, got {target}')
            return
        if self.reference is None:
            self._answer('refused: no position known yet (no joint_states received)')
            return
        ref = self.reference
        start = float(ref.derivatives(ref.end_time)[0])
        t_f, alpha, delta, rule, vt = (x.value for x in self.get_parameters(
            ['t_f', 'alpha', 'delta', 'rule', 'vt']))
        if target == start or (alpha > 0 and delta > 0):
            self._plan(start, target, t_f, alpha, delta)      # nothing to design
            return
        # designed in this callback (~0.3-0.5 s): the reference stops for that long and the
        # plant's watchdog holds 0 V meanwhile.  A planner thread took the GIL from the
        # control loop of a single-process graph, a planner process the CPU at start: both
        # made the one-process bridge loop unstable (see the session notes)
        sc = self.scenario
        kind, alpha, delta = design_move(sc.platform, sc.payload, vt, target - start, t_f, rule)
        if kind != 'ok':
            self._answer(f'refused: {alpha}')
            return
        self._plan(start, target, t_f, alpha, delta)

    def _plan(self, start: float, target: float, t_f: float, alpha: float,
              delta: float) -> None:
        try:
            if target == start:
                def build(t0: float) -> Any:
                    return Step(target, start, t0)
                text = f'accepted: {start:.6g} -> {target:.6g} rad (already there)'
            else:
                PolynomialTrajectory(alpha, delta, target - start, t_f, start, 0.0)  # checks

                def build(t0: float) -> Any:
                    return PolynomialTrajectory(alpha, delta, target - start, t_f, start, t0)
                text = (f'accepted: {start:.6g} -> {target:.6g} rad in {t_f:g} s '
                        f'(alphaM {alpha:.6g}, deltaM {delta:.6g})')
        except FlexarmError as exc:
            self._answer(f'refused: {exc}')
            return
        if self._next is not None:
            self.get_logger().info(f'superseded: {self._next[1]}')
        self._next = (build, text)
        self._answer(text)

    def _answer(self, text: str) -> None:
        status = String()
        status.data = text
        if text.startswith('accepted'):       # one call site per severity (rcutils)
            self.get_logger().info(text)
        else:
            self.get_logger().error(text)
        self.pub_status.publish(status)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``trajectory_server``."""
    return spin_node(TrajectoryServer, args)
