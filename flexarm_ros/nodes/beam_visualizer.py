"""beam_visualizer: the deflected beam for RViz and Foxglove, off the control path.

Reads the arm as the sensors see it: ``joint_states`` (joint ``motor``, the encoder) and
``coupling_torque`` (N m at the beam root), joined by stamp, the tip angle the gauge implies
(2.68) (:func:`flexarm_core.estimation.tip_estimate`); with ``source: ground_truth`` the
simulated plant's true ``motor`` and ``tip`` of ``ground_truth/joint_states`` instead.  The
tip reference comes from ``reference``.  At ``rate`` Hz of the samples' own time (every
sample of a lockstep run is shown at that rate of simulated time) it publishes, stamped
with the sample shown:

* ``beam/markers`` (visualization_msgs/MarkerArray, frame ``frame_id``, default
  ``flexarm_base``): namespace ``beam`` (LINE_STRIP, the beam as the chain of
  :func:`flexarm_core.beam.beam_points`, m), ``payload`` (SPHERE at the tip), ``reference``
  (LINE_STRIP from the hub along the tip reference, the ghost of where the tip should be),
  ``hub`` (CYLINDER at the motor);
* ``beam/joint_states`` (sensor_msgs/JointState): the angles of the URDF's joints
  (``motor``, ``beam_1`` .. ``beam_10``, rad; :func:`flexarm_core.beam.joint_positions`),
  for ``robot_state_publisher`` (remap its ``joint_states``) with ``config/urdf/``.

Nothing here feeds the control loop, and a deflection it cannot draw (beyond +-1 rad) or a
bad input value is skipped and counted (``beam_visualizer: inputs``).
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from flexarm_core.beam import beam_points, joint_names, joint_positions
from flexarm_core.estimation import tip_estimate
from flexarm_core.scenario import load_scenario
from flexarm_ros.common import (beam_markers, declare_value, FlexarmNode, InputMonitor,
                                read_joint, SAMPLES_IN, spin_node, stamp_ns, StampJoin)
from flexarm_ros.graph import intra

SOURCES = ('sensors', 'ground_truth')


class BeamVisualizer(FlexarmNode):
    """Markers and URDF joint angles of the deflected beam."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('beam_visualizer', **kwargs)
        path = declare_value(self, 'scenario', '', 'scenario YAML (link length, stiffness, '
                             'payload)', read_only=True)
        sc = load_scenario(path or None)
        self.length = float(sc.platform.link.length)
        self.stiffness = float(sc.platform.link.stiffness)
        self.payload = float(sc.payload)
        self.source = declare_value(self, 'source', 'sensors', "'sensors': the encoder and the "
                                    "gauge's tip (2.68); 'ground_truth': the simulated "
                                    "plant's true angles", read_only=True)
        if self.source not in SOURCES:
            from flexarm_core.errors import ConfigError
            raise ConfigError(f'must be one of {", ".join(SOURCES)}, got {self.source!r}',
                              key='source')
        self.rate = declare_value(self, 'rate', 30.0, "frames a second of the samples' time "
                                  '(Hz)', 0.1, 500.0)
        self.frame_id = declare_value(self, 'frame_id', 'flexarm_base', 'frame of the markers '
                                      '(the URDF base link)', read_only=True)
        self.declared()
        self.inputs_bad = InputMonitor(self)
        self.pub = self.create_publisher(MarkerArray, 'beam/markers', 10)
        self.pub_js = self.create_publisher(JointState, 'beam/joint_states', 10)
        self._next: int | None = None          # ns: the next sample time to show
        self._ref = math.nan
        # (intra: in a container the per-sample topics are handed over in the process)
        intra.subscription(self, JointState, 'reference', self._on_ref, SAMPLES_IN)
        if self.source == 'ground_truth':
            intra.subscription(self, JointState, 'ground_truth/joint_states', self._on_gt,
                               SAMPLES_IN)
        else:
            self.join = StampJoin(('m', 'g'))
            intra.subscription(self, JointState, 'joint_states', self._on_js, SAMPLES_IN)
            intra.subscription(self, WrenchStamped, 'coupling_torque', self._on_g, SAMPLES_IN)

    def apply(self, params: list[Any]) -> None:
        for p in params:
            if p.name == 'rate':
                self.rate = float(p.value)

    def _on_ref(self, msg: JointState) -> None:
        r, cause = read_joint(msg, 'tip')
        value = self.inputs_bad.take('reference', 'r', r, cause)
        if value is not None:
            self._ref = value

    def _on_js(self, msg: JointState) -> None:
        m, cause = read_joint(msg, 'motor')
        self._join('m', msg.header.stamp, self.inputs_bad.take('joint_states', 'm', m, cause))

    def _on_g(self, msg: WrenchStamped) -> None:
        g = self.inputs_bad.take('coupling_torque', 'g', msg.wrench.torque.z, '')
        self._join('g', msg.header.stamp, g)

    def _join(self, name: str, stamp: Any, value: float | None) -> None:
        if value is None:
            return
        got = self.join.add(name, stamp_ns(stamp), value)
        if got is not None:
            tip = float(tip_estimate(got['m'], got['g'], self.stiffness))
            self._show(stamp, got['m'], tip)

    def _on_gt(self, msg: JointState) -> None:
        m, cm = read_joint(msg, 'motor')
        t, ct = read_joint(msg, 'tip')
        m = self.inputs_bad.take('ground_truth/joint_states', 'm', m, cm)
        t = self.inputs_bad.take('ground_truth/joint_states', 't', t, ct)
        if m is not None and t is not None:
            self._show(msg.header.stamp, m, t)

    def _show(self, stamp: Any, theta_m: float, theta_t: float) -> None:
        """Publish the frame of this sample if its time has come."""
        k = stamp_ns(stamp)
        if self._next is not None and self._next - 10 ** 9 <= k < self._next:
            return                                 # not yet (a new run starts over)
        if abs(theta_t - theta_m) > 1.0:
            self.inputs_bad.bad('joint_states', f'deflection {theta_t - theta_m:.3g} rad '
                                'beyond the +-1 rad the beam is drawn for')
            return
        self._next = k + int(round(1e9 / self.rate))
        points = beam_points(theta_m, theta_t, self.length)
        self.pub.publish(beam_markers(stamp, self.frame_id, points, self._ref, self.length,
                                      self.payload))
        js = JointState()
        js.header.stamp = stamp
        js.name = joint_names()
        js.position = [float(q) for q in joint_positions(theta_m, theta_t)]
        self.pub_js.publish(js)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``beam_visualizer``."""
    return spin_node(BeamVisualizer, args)
