"""trajectory_server: plans the chapter 3 trajectory and publishes the reference.

On every ``/clock`` tick it publishes ``reference`` (sensor_msgs/JointState, stamp = the
tick): joint ``tip`` with position, velocity and effort = theta, theta', theta'' (rad, rad/s,
rad/s^2) and joint ``tip_d34`` with position = theta''' (rad/s^3), velocity = theta''''
(rad/s^4), the analytic derivatives the inversion and the split robust loop need.

No motion without a goal: a server that starts (or restarts) holds the arm where the plant
says it is, and only the plant: at the sample of the plant's run event (``run_events``: a
start or a reset, which carries the encoder's angle there), or, joining a run already
going, at the first ``joint_states`` stamped with a later tick of the plant's ``/clock`` (a
stranger's message stamped at the run's start or out of step with the clock is never
taken).  Until then it publishes nothing and the plant's age rule holds 0 V;
``play_scenario: true`` plays the scenario's reference instead (lockstep runs, the demo).
A goal (std_msgs/Float64 target angle on ``goal``) is designed off the sample path, in a
planner process the server starts with itself (:mod:`flexarm_core.planner`, which never
blocks the executor: a flood of goals costs a message each), with the
parameters ``t_f``, ``alpha``, ``delta`` (rad/s^2, rad/s^4; both > 0: used as given,
nothing to design) and ``rule``; meanwhile the reference in force (or the hold) goes on,
one message per tick.  The plan starts at the first tick after its design arrived: from
rest, or, during a motion, joined to it (:func:`flexarm_core.trajectory.join_move`: the
motion plus the move of the remaining displacement, as smooth as the motion at the joint)
when the sum stays within the command budget and the material limit, else at the end of the
motion.  A newer goal supersedes one being designed or waiting.  The answer, ``accepted:
...`` (saying when it starts) or ``refused: <the violated constraint>``, goes on
``reference/status`` (std_msgs/String) once planned.  With ``inversion`` = beam | system
the message also carries joint ``motor``: the inverted motor reference (3.6)/(3.8) for the
scenario's payload and ``a``.

``~/identify`` (std_srvs/Trigger) runs the scenario's identification experiment
(``reference: {type: identification}``, :mod:`flexarm_core.identification`) from where the
arm holds, its first move ``reference.t0`` s after the call; refused (with the reason) while
the arm moves or a goal is being planned, or when the scenario's reference is another type.
Goals are refused while the experiment runs; at its end the arm holds where it started.

A goal with a deadline comes on ``goal/stamped`` (sensor_msgs/JointState, joint ``tip``,
position = target, header.stamp = the latest ROS time at which the move may start; 0 = no
deadline): a goal whose deadline has passed when its move would start is refused
(``refused: deadline ...``) and never executed; ``flexarm goal --timeout`` sends that.

Safety: a ``/clock`` that goes back in time or jumps forward by more than
``max_clock_jump`` s is refused (no reference for it, counted); a new run or a ``~/reset``
of the plant (``run_events``) drops every goal and re-seeds the hold at the arm's present
position (no motion after a reset without a goal).  ``/diagnostics``
(``trajectory_server: reference``) counts the refused ticks, the goals accepted, refused and
expired, and goes WARN for 2 s after a refused tick.
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from flexarm_core.errors import FlexarmError
from flexarm_core.identification.experiment import (identification_reference,
                                                    IdentificationReference)
from flexarm_core.planner import PlannerProcess, Reply
from flexarm_core.safety import HoldLast, INPUT_BOUND
from flexarm_core.scenario import load_scenario
from flexarm_core.trajectory import ArmLimits, join_move, PolynomialTrajectory, RULES
from flexarm_core.trajectory.inversion import invert
from flexarm_core.trajectory.reference import Step, Superposition
from flexarm_ros.common import (declare_value, Diagnostics, FlexarmNode, read_joint,
                                realtime_setup, RunEvents, SAMPLES_IN, SAMPLES_OUT, set_stamp,
                                spin_node, stamp_ns, steady_timer)
from flexarm_ros.graph import intra

NS = 1e-9
INVERSIONS = ('none', 'beam', 'system')


class _Goal(NamedTuple):
    """A goal taken: request id, final angle of the reference then (rad), target, t_f, vt."""

    id: int
    start: float
    target: float
    t_f: float
    vt: float
    deadline: float = 0.0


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
        self.vt = declare_value(self, 'vt', 0.0, 'command budget (V); 0 = 60 % of range', 0.0,
                                1e3)
        self.inversion = declare_value(self, 'inversion', 'none', 'none | beam | system: also '
                                       'publish the inverted motor reference (joint motor)')
        self.a = declare_value(self, 'a', 0.02, 'motor-loop time constant of (3.8) (s)', 1e-5,
                               1.0)
        self.max_jump = declare_value(self, 'max_clock_jump', 1.0, 'largest forward step of '
                                      '/clock taken (s); a larger one or one back is refused',
                                      1e-4, 1e6)
        realtime_setup(self)
        self.declared()
        self.counts = {'clock refused': 0, 'goals accepted': 0, 'goals refused': 0,
                       'goals expired': 0, 'resets': 0}
        self._refused_at = -1e9
        self.diag = Diagnostics(self, 'reference', self.scenario.platform.name)
        # no motion without a goal: unless asked to play the scenario, hold the position
        # the encoder reports first (None until then: no reference, the plant holds 0 V)
        self.reference: Any = self.scenario.build_reference() if self.play else None
        self._next: tuple[Any, str] | None = None      # a planned move waiting for rest
        self._requests = 0
        self._wanted: _Goal | None = None              # the goal being designed
        self._ready: tuple[_Goal, float, float] | None = None    # planned: starts next tick
        self.planner = PlannerProcess()                # warm before the first goal
        rel = SAMPLES_IN
        self.pub = intra.publisher(self, JointState, 'reference', SAMPLES_OUT)
        self.pub_status = self.create_publisher(String, 'reference/status', 10)
        self._js = None if self.play else self.create_subscription(
            JointState, 'joint_states', self._on_js, rel)
        intra.subscription(self, Clock, '/clock', self._on_clock, rel)
        self.create_subscription(Float64, 'goal', self._on_goal, 10)
        self.create_subscription(JointState, 'goal/stamped', self._on_goal_stamped, 10)
        self.create_service(Trigger, '~/identify', self._on_identify)
        self._now: float | None = None
        self._jump: float | None = None       # a refused forward jump of /clock
        self._js_last: tuple[int, float] | None = None     # (stamp ns, motor) not yet held
        self.events = RunEvents(self, self._on_event, lambda _ev: self._seed())
        steady_timer(self, 1.0, self._diagnose)

    def apply(self, params: list[Any]) -> None:
        for p in params:
            if p.name == 'max_clock_jump':
                self.max_jump = float(p.value)

    def _diagnose(self) -> None:
        recent = time.monotonic() - self._refused_at < 2.0
        self.diag.update('warn' if recent else 'ok',
                         '/clock refused (back in time or a jump)' if recent else '',
                         lambda: dict(self.counts))

    def _on_event(self, event: dict[str, Any]) -> None:
        """A new run or a reset of the plant: drop the goals, hold where the arm is."""
        self.counts['resets'] += 1
        self._next = self._ready = self._wanted = None
        self.reference = None
        self._js_last = None
        self._now = None                    # a new run's clock starts again
        if self._js is None:
            self._js = self.create_subscription(JointState, 'joint_states', self._on_js,
                                                SAMPLES_IN)
        self.get_logger().warn(f"plant {event['event']} (run {event['run']}): goals dropped, "
                               'holding the arm where it is')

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
        self._js_last = (stamp_ns(msg.header.stamp), m)
        self._seed()

    def _seed(self) -> None:
        """Hold the arm where the plant says it is, once the plant has said so.

        At the tick of the plant's newest run event, the event's encoder angle; at a later
        tick, a ``joint_states`` stamped with that tick (the plant's sample of it).
        """
        ev = self.events.latest
        if self.reference is not None or self._now is None or ev is None:
            return
        now = round(self._now / NS)
        at = round(ev['time'] / NS)
        if now == at:
            m = ev['position']
        elif self._js_last is not None and self._js_last[0] == now and now > at:
            m = self._js_last[1]
        else:
            return
        self.reference = Step(m, m, 0.0)             # hold here
        self.get_logger().info(f'holding the arm at {m:.6g} rad until a goal')
        if self._js is not None:
            self.destroy_subscription(self._js)      # the hold was all it was read for
            self._js = None
        self._js_last = None

    def _on_clock(self, msg: Clock) -> None:
        t = stamp_ns(msg.clock) * NS
        if self._now is not None and (t < self._now or t - self._now > self.max_jump):
            # back in time: refused, always (a hand-made stamp 0, a stranger); a jump forward
            # is refused unless the clock goes on from there (a link that was down): the
            # next tick within max_clock_jump of the refused one is taken, the gap logged
            gap = self._jump
            self._jump = t if t > self._now else None
            if gap is not None and t > self._now and 0 < t - gap <= self.max_jump:
                self.get_logger().warn(f'/clock resumed at {t:.6g} s after a gap from '
                                       f'{self._now:.6g} s')
                self._jump = None
            else:
                self.counts['clock refused'] += 1
                self._refused_at = time.monotonic()
                self.get_logger().warn(f'/clock {t:.6g} s refused after {self._now:.6g} s '
                                       f'(back in time or a jump over {self.max_jump:g} s)',
                                       throttle_duration_sec=1.0)
                self._diagnose()
                return
        self._now = t
        if self.reference is None:
            self._seed()
        if self.reference is None:
            return
        for reply in self.planner.poll():            # designs that arrived since the last tick
            self._on_design(reply)
        if self._ready is not None:                  # a plan starts at this sample
            goal, alpha, delta = self._ready
            self._ready = None
            self._start(goal, alpha, delta, t)
        if self._next is not None and t >= self.reference.end_time:
            build, text = self._next
            self._next = None
            self.reference = build(t)                # the move starts at this sample
            self.get_logger().info(f'{text}: starting at {t:.6g} s')
        if isinstance(self.reference, (Superposition, IdentificationReference)) and \
                t >= self.reference.end_time:
            self.reference = Step(self.reference.target, self.reference.target)   # at rest
        d = self.reference.derivatives(t)
        msg = reference_message(d, t)
        msg.header.frame_id = self.events.key      # the run event it was computed after
        inv = self.get_parameter('inversion').value
        if inv != 'none':
            w0 = self.scenario.platform.omega0(self.scenario.payload)
            msg.name.append('motor')
            msg.position.append(float(invert(d, inv, w0, self.get_parameter('a').value)))
            msg.velocity.append(0.0)
            msg.effort.append(0.0)
        self.pub.publish(msg)

    def _on_identify(self, request: Any, response: Any) -> Any:
        """Start the identification experiment from the held position (std_srvs/Trigger)."""
        cfg = dict(self.scenario.data.get('reference') or {})
        ref = self.reference
        why = None
        if cfg.get('type') != 'identification':
            why = (f"the scenario's reference is {cfg.get('type', 'step')!r}, not an "
                   'identification experiment (reference.type: identification)')
        elif ref is None:
            why = 'no position known yet (no joint_states received)'
        elif (self._now or 0.0) < ref.end_time or self._next is not None or \
                self._ready is not None or self._wanted is not None:
            why = ('the arm is moving or a goal is being planned (motion until '
                   f'{ref.end_time:.6g} s)')
        if why is None:
            lead = float(cfg.get('t0', 0.5))
            cfg.update(start=float(ref.target), t0=(self._now or 0.0) + lead)
            try:
                exp = identification_reference(cfg, self.scenario, self.scenario.source)
            except FlexarmError as exc:
                why = str(exc)
        response.success = why is None
        if why is not None:
            response.message = f'refused: {why}'
        else:
            self.reference = exp
            response.message = (f'accepted: identification experiment from {exp.start:.6g} '
                                f'rad, {exp.moves} moves, first at {exp.t0:.6g} s, last ending '
                                f'at {exp.end_time:.6g} s, rest until {exp.duration:.6g} s')
        self._answer(response.message)
        return response

    def _on_goal_stamped(self, msg: JointState) -> None:
        """A goal with a deadline (joint ``tip``; the stamp: latest start, ROS time)."""
        target, cause = read_joint(msg, 'tip')
        if cause:
            self._answer(f'refused: goal/stamped must carry joint tip ({cause})')
            return
        self._on_goal(Float64(data=target), stamp_ns(msg.header.stamp) * NS)

    def _on_goal(self, msg: Float64, deadline: float = 0.0) -> None:
        """Take a goal: designed by the planner process, started at a later sample."""
        target = float(msg.data)
        if deadline > 0 and self._now is not None and self._now > deadline:
            self.counts['goals expired'] += 1
            self._answer(f'refused: deadline {deadline:.6g} s passed at {self._now:.6g} s '
                         '(received too late)')
            return
        if isinstance(self.reference, IdentificationReference):
            self._answer('refused: the identification experiment runs until '
                         f'{self.reference.end_time:.6g} s')
            return
        if not HoldLast().good(target):
            self._answer(f'refused: goal must be a finite angle within +-{INPUT_BOUND:g} '
                         f'rad, got {target}')
            return
        if self.reference is None:
            self._answer('refused: no position known yet (no joint_states received)')
            return
        t_f, alpha, delta, rule, vt = (x.value for x in self.get_parameters(
            ['t_f', 'alpha', 'delta', 'rule', 'vt']))
        if self._next is not None:                   # a move waiting for rest: replaced
            self.get_logger().info(f'superseded: {self._next[1]}')
            self._next = None
        if self._wanted is not None:                 # one being designed or about to start
            self._answer(f'refused: superseded by a newer goal ({target:.6g} rad) before it '
                         'started')
        self._requests += 1
        goal = _Goal(self._requests, float(self.reference.target), target, float(t_f),
                     float(vt), float(deadline))
        self._wanted = goal                          # older designs in flight are dropped
        if target == goal.start or (alpha > 0 and delta > 0):
            self._ready = (goal, float(alpha), float(delta))     # nothing to design
            return
        self._ready = None
        sc = self.scenario
        self.planner.submit(goal.id, sc.platform, sc.payload, goal.vt, target - goal.start,
                            goal.t_f, rule)

    def _on_design(self, reply: Reply) -> None:
        goal = self._wanted
        if goal is None or reply.id != goal.id:
            return                                   # a superseded goal's design
        if reply.kind != 'ok':
            self._wanted = None
            self._answer(f'refused: {reply.alpha}')
            return
        self.get_logger().debug(f'goal {goal.id} designed in {reply.seconds:.3g} s')
        self._ready = (goal, float(reply.alpha), reply.delta)

    def _start(self, goal: '_Goal', alpha: float, delta: float, t: float) -> None:
        """Start (or queue) a planned goal at the sample ``t`` (s)."""
        self._wanted = None
        if goal.deadline > 0 and t > goal.deadline:
            self.counts['goals expired'] += 1
            self._answer(f'refused: deadline {goal.deadline:.6g} s passed: the move would '
                         f'start at {t:.6g} s (never executed)')
            return
        ref, start, target = self.reference, goal.start, goal.target
        if target == start:
            self._answer(f'accepted: {start:.6g} -> {target:.6g} rad (already there)')
            return
        head = (f'accepted: {start:.6g} -> {target:.6g} rad in {goal.t_f:g} s '
                f'(alphaM {alpha:.6g}, deltaM {delta:.6g})')
        try:
            sc = self.scenario
            lim = ArmLimits.for_platform(sc.platform, sc.payload, goal.vt or None)
            joined, why = join_move(ref, alpha, delta, target - start, goal.t_f, t, lim)
        except FlexarmError as exc:
            self._answer(f'refused: {exc}')
            return
        if joined is not None:
            self.reference = joined
            moving = t < ref.end_time
            self._answer(f'{head}, {"joined to the motion" if moving else "starting"} at '
                         f'{t:.6g} s')
            return

        def build(t0: float) -> Any:
            return PolynomialTrajectory(alpha, delta, target - start, goal.t_f, start, t0)
        self._next = (build, head)
        self._answer(f'{head}, starting when the current motion ends ({why})')

    def destroy_node(self) -> None:
        """End the planner process with the node."""
        self.planner.close()
        super().destroy_node()

    def _answer(self, text: str) -> None:
        status = String()
        status.data = text
        self.counts['goals accepted' if text.startswith('accepted') else 'goals refused'] += 1
        if text.startswith('accepted'):       # one call site per severity (rcutils)
            self.get_logger().info(text)
        else:
            self.get_logger().error(text)
        self.pub_status.publish(status)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``trajectory_server``."""
    return spin_node(TrajectoryServer, args)
