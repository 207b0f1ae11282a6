"""strain_torque_estimator: raw gauge volts -> coupling torque and tip estimate.

Subscribes ``strain_gauge/raw`` (WrenchStamped, torque.z in V) and, from the first time
``tip/joint_states`` has a subscriber on, ``joint_states`` (motor); publishes
``coupling_torque`` (WrenchStamped, torque.z in N m, same stamp) and ``tip/joint_states``
(joint ``tip``: theta_te = theta_m - G/c (2.68)).  Calibration
``gain`` (V per N m) and ``offset`` (V) default to the platform's gauge; the ``~/tare``
service (std_srvs/Trigger) sets the offset to the mean of the last ``tare_samples`` raw
readings, taken at rest.  ``lowpass_cutoff`` (rad/s) adds a first-order low-pass
(exact discretisation) on the torque; 0 = off (the default, and what flexarm simulate does).
"""

from __future__ import annotations

from collections import deque
import math
from typing import Any

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from flexarm_core.estimation import tip_estimate
from flexarm_core.scenario import load_scenario
from flexarm_core.sensors import StrainCalibration
from flexarm_ros.common import (declare_value, FlexarmNode, InputMonitor, read_joint,
                                realtime_setup, RunEvents, SAMPLES_IN, SAMPLES_OUT, spin_node,
                                stamp_ns, StampJoin, steady_timer)
from flexarm_ros.graph import intra


class StrainTorqueEstimator(FlexarmNode):
    """Gauge calibration node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('strain_torque_estimator', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (platform)', read_only=True)
        sc = load_scenario(path or None)
        sens = sc.sensors()
        gain = declare_value(self, 'gain', float(sens.calibration.gain),
                             'gauge gain (V per N m)', 1e-9, 1e9)
        offset = declare_value(self, 'offset', float(sens.calibration.offset),
                               'gauge offset (V)', -1e3, 1e3)
        self.stiffness = declare_value(self, 'stiffness', float(sc.platform.link.stiffness),
                                       'beam stiffness c for (2.68) (N m/rad)', 1e-9, 1e9)
        self.tare_n = declare_value(self, 'tare_samples', 100, 'samples averaged by ~/tare',
                                    1, 100000)
        self.lowpass = declare_value(self, 'lowpass_cutoff', 0.0, 'first-order low-pass on '
                                     'the torque (rad/s); 0 = off', 0.0, 1e5)
        self.dt = float(sc.sample_time)
        self._lp: float | None = None
        self.cal = StrainCalibration(gain, offset)
        realtime_setup(self)
        self.declared()
        rel = SAMPLES_IN
        self.pub_g = intra.publisher(self, WrenchStamped, 'coupling_torque', SAMPLES_OUT)
        self.pub_tip = intra.publisher(self, JointState, 'tip/joint_states', SAMPLES_OUT)
        intra.subscription(self, WrenchStamped, 'strain_gauge/raw', self._on_raw, rel)
        # joint_states only once someone listens to the tip estimate: a delivery fewer per
        # sample on the lockstep critical path otherwise (+9 % steps/s across processes)
        self._js_sub: Any = None
        self._tip_timer = steady_timer(self, 0.2, self._check_tip_listeners)
        self.create_service(Trigger, '~/tare', self._on_tare)
        self._raw: deque[float] = deque(maxlen=self.tare_n)
        self.join = StampJoin(('m', 'g'))
        self.events = RunEvents(self, self._on_event)
        self.inputs_bad = InputMonitor(self)
        self._last: tuple[int, Any] | None = None     # (stamp, coupling_torque sent)

    def _check_tip_listeners(self) -> None:
        if self.pub_tip.get_subscription_count() > 0:
            self._js_sub = intra.subscription(self, JointState, 'joint_states', self._on_js,
                                              SAMPLES_IN)
            self._tip_timer.cancel()
            self.destroy_timer(self._tip_timer)
            self.get_logger().info('tip/joint_states has a listener: subscribing joint_states')

    def check(self, params: list[Any]) -> str | None:
        for p in params:
            if p.name in ('gain', 'stiffness') and not p.value > 0:
                unit = 'V per N m' if p.name == 'gain' else 'N m/rad'
                return f'{p.name} must be > 0 {unit}, got {p.value}'
            if p.name == 'lowpass_cutoff' and p.value < 0:
                return f'lowpass_cutoff must be >= 0 rad/s, got {p.value}'
        return None

    def apply(self, params: list[Any]) -> None:
        gain, offset = self.cal.gain, self.cal.offset
        for p in params:
            if p.name == 'gain':
                gain = float(p.value)
            elif p.name == 'offset':
                offset = float(p.value)
            elif p.name == 'lowpass_cutoff':
                self.lowpass = float(p.value)
            elif p.name == 'stiffness':
                self.stiffness = float(p.value)
            elif p.name == 'tare_samples':
                self._raw = deque(self._raw, maxlen=int(p.value))
        self.cal = StrainCalibration(gain, offset)

    def _on_tare(self, _req: Any, resp: Any) -> Any:
        if not self._raw:
            resp.success = False
            resp.message = 'no raw gauge samples received yet'
            return resp
        self.cal = self.cal.tared(list(self._raw))
        self.set_parameters([rclpy_param('offset', self.cal.offset)])
        resp.success = True
        resp.message = f'offset = {self.cal.offset:.6g} V from {len(self._raw)} samples'
        return resp

    def _on_event(self, _event: dict[str, Any]) -> None:
        """A new run or a reset of the plant: the stamps start over."""
        self.join.restart()
        self._last = None

    def _on_raw(self, msg: WrenchStamped) -> None:
        key = stamp_ns(msg.header.stamp)
        if self._last is not None and key < self._last[0]:
            # older than the newest sample (a hand-made stamp 0, a stranger): refused, the
            # filter and the tare untouched
            self.inputs_bad.bad('strain_gauge/raw', 'stamp older than the newest sample '
                                '(refused)')
            return
        raw = self.inputs_bad.take('strain_gauge/raw', 'raw', float(msg.wrench.torque.z))
        if self._last is not None and key == self._last[0]:
            self.pub_g.publish(self._last[1])  # the plant repeated a sample: same answer
            return
        if raw is None:
            return
        self._raw.append(raw)
        g = float(self.cal.torque(raw))
        if self.lowpass > 0:
            e = math.exp(-self.lowpass * self.dt)
            self._lp = g if self._lp is None else e * self._lp + (1 - e) * g
            g = self._lp
        out = WrenchStamped()            # a received message is not modified (shared)
        out.header.stamp = msg.header.stamp
        out.header.frame_id = 'beam_root'
        out.wrench.torque.z = g
        self.pub_g.publish(out)
        self._last = (key, out)
        self._tip(key, 'g', g, msg.header)

    def _on_js(self, msg: JointState) -> None:
        m = self.inputs_bad.take('joint_states', 'm', *read_joint(msg, 'motor'))
        if m is not None:
            self._tip(stamp_ns(msg.header.stamp), 'm', m, msg.header)

    def _tip(self, key: int, name: str, value: float, header: Any) -> None:
        if self.pub_tip.get_subscription_count() == 0:
            return                     # nobody listens: no tip estimate to build
        sample = self.join.add(name, key, value)
        if sample is not None:
            tip = JointState()
            tip.header = header
            tip.name = ['tip']
            tip.position = [float(tip_estimate(sample['m'], sample['g'], self.stiffness))]
            self.pub_tip.publish(tip)


def rclpy_param(name: str, value: float) -> Any:
    """An rclpy Parameter (deferred import keeps the module light)."""
    from rclpy.parameter import Parameter
    return Parameter(name, Parameter.Type.DOUBLE, value)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``strain_torque_estimator``."""
    return spin_node(StrainTorqueEstimator, args)
