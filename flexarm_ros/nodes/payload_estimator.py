"""payload_estimator: the chapter 5 estimator on ``joint_states`` + ``coupling_torque``.

Publishes ``payload`` (std_msgs/Float64, kg, latched: ``common.LATCHED``) once per accepted
estimate and ``payload/std`` (kg) every sample (the window's standard deviation);
``~/reset`` (std_srvs/Trigger) starts a new estimation (e.g. after a payload change), and
so does a new run of the plant (``run_events``: its clock and arm start over, so the
estimator's filter and differences would otherwise run across the jump).
Samples this node never read (keep-last: it fell behind) are bridged from the stamps, and
after more than ``estimation.MAX_BRIDGE`` missing the estimates are withheld while the
filter forgets the gap (logged): a stalled estimator gives no estimate, never a wrong one.
Parameters: ``wf`` (rad/s, 0 = no filter), ``window``, ``rule`` (relative | printed),
``rel_tol``, ``sigma_m`` (kg), ``beam_correction``.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from flexarm_core.errors import FlexarmError
from flexarm_core.estimation import estimator_from_config
from flexarm_core.scenario import load_scenario
from flexarm_ros.common import (declare_value, FlexarmNode, InputMonitor, LATCHED, read_joint,
                                realtime_setup, RunEvents, SAMPLES_IN, SAMPLES_OUT, spin_node,
                                stamp_ns, StampJoin)
from flexarm_ros.graph import intra


class PayloadEstimatorNode(FlexarmNode):
    """Streaming payload estimator node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('payload_estimator', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (platform, sample time)',
                             read_only=True)
        self.scenario = load_scenario(path or None)
        self.cfg = {
            'wf': declare_value(self, 'wf', 10.0, 'filter cut-off (rad/s); 0 = none', 0.0, 1e4),
            'window': declare_value(self, 'window', 100, 'estimates in the window', 2, 100000),
            'rule': declare_value(self, 'rule', 'relative', 'relative | printed'),
            'rel_tol': declare_value(self, 'rel_tol', 0.15, 'relative acceptance threshold',
                                     1e-6, 10.0),
            'sigma_m': declare_value(self, 'sigma_m', 1e-3, 'printed threshold (kg)', 1e-9,
                                     10.0),
            'beam_correction': declare_value(self, 'beam_correction', False,
                                             'subtract m_b/4 (5.5.1)'),
        }
        self.est = self._build(self.cfg)
        self._pending: tuple[dict[str, Any], Any] | None = None
        realtime_setup(self)
        self.declared()
        rel = SAMPLES_IN
        self.pub = self.create_publisher(Float64, 'payload', LATCHED)
        self.pub_std = intra.publisher(self, Float64, 'payload/std', SAMPLES_OUT)
        intra.subscription(self, JointState, 'joint_states', self._on_js, rel)
        intra.subscription(self, WrenchStamped, 'coupling_torque', self._on_g, rel)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.join = StampJoin(('m', 'g'))
        self.events = RunEvents(self, self._on_event)
        self.inputs_bad = InputMonitor(self)
        self._published = False

    def _on_event(self, event: dict[str, Any]) -> None:
        """Start a new estimation on a new run of the plant, as ``~/reset`` does.

        A new run's clock starts from 0 and its arm where the run starts; a reset of the
        plant (a trip cleared) goes on with the same samples: the join restarts, the
        estimator keeps its history.
        """
        self.join.restart()
        if event['event'] == 'start':
            self.est.reset()
            self._published = False
            self.get_logger().info(f"plant start (run {event['run']}): estimation restarted")

    def _build(self, cfg: dict[str, Any]) -> Any:
        c = dict(cfg)
        c['wf'] = None if not c['wf'] else float(c['wf'])
        return estimator_from_config(c, self.scenario.platform, self.scenario.sample_time)

    def check(self, params: list[Any]) -> str | None:
        new = dict(self.cfg)
        for p in params:
            if p.name in new:
                new[p.name] = p.value
        try:
            self._pending = (new, self._build(new))
        except FlexarmError as exc:
            self._pending = None
            return str(exc)
        return None

    def apply(self, params: list[Any]) -> None:
        if self._pending is not None:
            (self.cfg, self.est), self._pending = self._pending, None
            self._published = False

    def _on_reset(self, _req: Any, resp: Any) -> Any:
        self.est.reset()
        self._published = False
        resp.success = True
        resp.message = 'estimator reset'
        return resp

    def _old(self, topic: str, key: int) -> bool:
        """True (and counted) for a message stamped before the newest sample."""
        if self.join.old(key):
            self.inputs_bad.bad(topic, 'stamp older than the newest sample (refused)')
            return True
        return False

    def _on_js(self, msg: JointState) -> None:
        key = stamp_ns(msg.header.stamp)
        if self._old('joint_states', key):
            return
        m = self.inputs_bad.take('joint_states', 'm', *read_joint(msg, 'motor'))
        if m is not None:
            self._try(key, 'm', m)

    def _on_g(self, msg: WrenchStamped) -> None:
        key = stamp_ns(msg.header.stamp)
        if self._old('coupling_torque', key):
            return
        g = self.inputs_bad.take('coupling_torque', 'g', float(msg.wrench.torque.z))
        if g is not None:
            self._try(key, 'g', g)

    def _try(self, key: int, name: str, value: float) -> None:
        sample = self.join.add(name, key, value)   # a repeated sample is counted once
        if sample is None:
            return
        gaps = self.est.long_gaps
        st = self.est.update(np.array([sample['m']]), np.array([sample['g']]), key * 1e-9)
        if self.est.long_gaps != gaps:
            self.get_logger().warn(
                f'samples missing before {key * 1e-9:.6g} s (more than '
                f'{self.est.config.max_bridge}): bridged, estimates withheld for '
                f'{self.est.settle} samples ({self.est.bridged} samples bridged so far)')
        if self.pub_std.get_subscription_count():
            std = Float64()
            std.data = float(st.std[0])
            self.pub_std.publish(std)
        if st.accepted[0] and not self._published:
            out = Float64()
            out.data = float(st.payload[0])
            self.pub.publish(out)
            self._published = True
            self.get_logger().info(f'payload {out.data:.5f} kg accepted at '
                                   f'{st.time_accepted[0]:.3f} s')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``payload_estimator``."""
    return spin_node(PayloadEstimatorNode, args)
