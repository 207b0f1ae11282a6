"""trajectory_server: plans the chapter 3 trajectory and publishes the reference.

On every ``/clock`` tick it publishes ``reference`` (sensor_msgs/JointState, stamp = the
tick): joint ``tip`` with position, velocity and effort = theta, theta', theta'' (rad, rad/s,
rad/s^2) and joint ``tip_d34`` with position = theta''' (rad/s^3), velocity = theta''''
(rad/s^4), the analytic derivatives the inversion and the split robust loop need.  The
initial reference is the scenario's.  A goal (std_msgs/Float64 target angle on ``goal``)
replans from the current reference at the current time with the parameters ``t_f``,
``alpha``, ``delta`` (rad/s^2, rad/s^4; 0 = use ``rule``) and ``rule``; an infeasible goal
is refused: logged, reported on ``reference/status`` (std_msgs/String) and the old reference
kept.  With ``inversion`` = beam | system the message also carries joint ``motor``: the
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
from flexarm_core.scenario import load_scenario
from flexarm_core.trajectory import ArmLimits, design, PolynomialTrajectory, RULES
from flexarm_ros import intra
from flexarm_ros.common import (declare_value, FlexarmNode, SAMPLES_IN, SAMPLES_OUT, set_stamp,
                                spin_node, stamp_ns)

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


def derivatives_from_message(msg: JointState) -> list[float]:
    """Inverse of :func:`reference_message`: [theta, theta', theta'', theta''', theta'''']."""
    i = msg.name.index('tip')
    out = [msg.position[i], msg.velocity[i] if msg.velocity else 0.0,
           msg.effort[i] if msg.effort else 0.0, 0.0, 0.0]
    if 'tip_d34' in msg.name:
        j = msg.name.index('tip_d34')
        out[3] = msg.position[j]
        out[4] = msg.velocity[j] if msg.velocity else 0.0
    return out


class TrajectoryServer(FlexarmNode):
    """Reference generator node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('trajectory_server', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (initial reference, '
                             'platform limits)', read_only=True)
        self.scenario = load_scenario(path or None)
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
        self.reference = self.scenario.build_reference()
        self.declared()
        rel = SAMPLES_IN
        self.pub = intra.publisher(self, JointState, 'reference', SAMPLES_OUT)
        self.pub_status = self.create_publisher(String, 'reference/status', 10)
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

    def _on_clock(self, msg: Clock) -> None:
        t = stamp_ns(msg.clock) * NS
        self._now = t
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
        now = self._now
        start = float(self.reference.derivatives(now)[0])
        target = float(msg.data)
        status = String()
        try:
            p = self.get_parameters(['t_f', 'alpha', 'delta', 'rule', 'vt'])
            t_f, alpha, delta, rule, vt = (x.value for x in p)
            if target == start:
                self.reference = Step(target, start, now)
            else:
                if not (alpha > 0 and delta > 0):
                    lim = ArmLimits.for_platform(self.scenario.platform, self.scenario.payload,
                                                 vt if vt > 0 else None)
                    d = design(target - start, t_f, lim, rule)
                    alpha, delta = d.alpha, d.delta
                self.reference = PolynomialTrajectory(alpha, delta, target - start, t_f, start,
                                                      now)
            status.data = (f'accepted: {start:.6g} -> {target:.6g} rad in {t_f:g} s '
                           f'(alphaM {alpha:.6g}, deltaM {delta:.6g})')
            self.get_logger().info(status.data)
        except FlexarmError as exc:
            status.data = f'refused: {exc}'
            self.get_logger().error(status.data)
        self.pub_status.publish(status)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``trajectory_server``."""
    return spin_node(TrajectoryServer, args)
