"""Controller nodes: one node class over the flexarm_core controller registry.

Subscribes ``joint_states`` (motor), ``coupling_torque``, ``reference`` (see
trajectory_server), ``run_events`` and, for the adaptive controller, ``payload``; publishes
``motor_command/stamped`` (sensor_msgs/JointState, joint ``motor``, effort = V, stamped with
the sample it answers) once per sample, when the three stamped inputs of that sample have
arrived (lockstep-safe), and ``motor_command/deadline`` (latched std_msgs/Int32): the
command delay its loop tolerates on the scenario's plant
(:func:`flexarm_core.deadline.delay_margin`, also in ``~/status``), which bounds the
plant's and the bridge's ``max_command_age``.  An input
stamped before the last sample answered is refused and counted (``<node>: inputs``); a new
run or a ``~/reset`` of the plant (``run_events``) restarts the join and the controller's
state, primed at the arm's present position.  Every key of the scenario's ``controller``
mapping is a parameter; a change is validated by building the core configuration, or is
refused with the core's reason (e.g. ``controller.mu: must be in (0, 1)``).  The delay
margin of the new gains is computed in a planner process beside the node
(:class:`flexarm_core.planner.PlannerProcess`: 0.5-1.5 s, during which the loop goes on
with the gains in force and answers every sample); the new gains take effect with it, the
new deadline published first.
"""

from __future__ import annotations

import copy
import json
import math
import time
from typing import Any

from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Int32, String

from flexarm_core.control.base import Measurement
from flexarm_core.control.gaps import GapBridge
from flexarm_core.errors import ConfigError, FlexarmError
from flexarm_core.planner import PlannerProcess, Reply
from flexarm_core.scenario import load_scenario
from flexarm_ros.common import (DEADLINE, declare_value, Diagnostics, FlexarmNode, InputMonitor,
                                LATCHED, read_joint, realtime_setup, RunEvents, SAMPLES_IN,
                                SAMPLES_OUT, spin_node, stamp_ns, STAMPED_COMMAND, stamped_command,
                                StampJoin, steady_timer)
from flexarm_ros.graph import intra
from flexarm_ros.nodes.trajectory_server import derivatives_from_message

MARGIN_D_MAX = 20
"""Largest command delay (samples) tried for a controller's deadline."""

MAX_PAYLOAD = 100.0
"""kg: a payload estimate beyond it is refused (counted); the gains keep the last one."""


def controller_class(kind: str) -> Any:
    """The registered controller class of ``kind`` (plugins included), or ConfigError."""
    from flexarm_core.control.base import load_plugins
    kinds = load_plugins()
    if kind not in kinds:
        raise ConfigError(f'must be one of {", ".join(sorted(kinds))}, got {kind!r}',
                          key='kind')
    return kinds[kind]


class ControllerNode(FlexarmNode):
    """A flexarm_core controller behind topics and parameters.

    The kind is any name of the controller registry (:func:`flexarm_core.control.base.
    load_plugins`: the built-in kinds and the plugins of the ``flexarm.controllers``
    entry-point group); what the node declares comes from the class: the scenario's mapping
    when it is of that kind, else the class's ``node_defaults``, its ``tunable`` keys
    declared either way.
    """

    def __init__(self, kind: str, **kwargs: Any) -> None:
        cls = controller_class(kind)
        super().__init__(f'{kind}_controller', **kwargs)
        self.kind = kind
        declare_value(self, 'kind', kind, 'the controller kind (the registry name this node '
                      'runs)', read_only=True)
        path = declare_value(self, 'scenario', '', 'scenario YAML; its controller mapping is '
                             'used when its type matches this node', read_only=True)
        self.scenario = load_scenario(path or None)
        cfg = cls.node_config(dict(self.scenario.data['controller']),
                              self.scenario.sample_time)
        self.estimator_source = 'topic'
        self.payload: float | None = None          # last payload estimate received
        if cls.uses_payload_estimate:
            self.estimator_source = declare_value(
                self, 'estimator_source', 'topic', "'topic': the payload comes from "
                "payload_estimator; 'internal': the scenario's estimator runs in this node "
                '(what flexarm simulate does, sample for sample)', read_only=True)
            if self.estimator_source != 'internal':
                cfg['estimator'] = None
        self.cfg = cfg
        for key, value in cfg.items():
            if key in ('type', 'estimator', 'table') or value is None:
                continue
            cfg[key] = declare_value(self, key, value, f'controller {key} (see docs)')
        self.ctrl = self._build(cfg)
        self._pending: tuple[dict[str, Any], Any] | None = None
        self._gains_after: float | None = None
        self.margin = self._margin(cfg)
        # a gain change: (request, config, controller) waiting for its margin, computed in
        # a planner process started at the first change
        self._switch: tuple[int, dict[str, Any], Any] | None = None
        self._requests = 0
        self._planner: PlannerProcess | None = None
        steady_timer(self, 0.02, self._poll_margin)
        realtime_setup(self)
        self.declared()
        rel = SAMPLES_IN
        self._rel = SAMPLES_OUT
        # motor_command is offered only once every input is matched (DDS endpoint matching,
        # not just discovery): a plant that sees the publisher knows this controller can
        # answer its next sample (the lockstep start handshake)
        self.pub: Any = None
        self.pub_status = self.create_publisher(String, '~/status', LATCHED)
        self.pub_deadline = self.create_publisher(Int32, DEADLINE, LATCHED)
        self.pub_deadline.publish(Int32(data=self.margin.samples))
        self.get_logger().info(self.margin.describe())
        self.inputs = [
            intra.subscription(self, JointState, 'joint_states', self._on_js, rel),
            intra.subscription(self, WrenchStamped, 'coupling_torque', self._on_g, rel),
            intra.subscription(self, JointState, 'reference', self._on_ref, rel)]
        self._ready_timer = steady_timer(self, 0.02, self._check_inputs)
        if cls.uses_payload_estimate and self.estimator_source != 'internal':
            self.create_subscription(Float64, 'payload', self._on_payload, LATCHED)
        self.join = StampJoin(('m', 'g', 'r'))
        self.inputs_bad = InputMonitor(self)
        # samples this node never read (keep-last: it fell behind) are bridged, so that its
        # filters never take a gap for one sample (a kick of the command)
        self.gaps = GapBridge(self.scenario.sample_time)
        self._restarted = (0, -math.inf)
        self.diag_samples = Diagnostics(self, 'samples', self.get_name())
        steady_timer(self, 1.0, self._report_samples)
        self._answer: Any = None   # the command sent for join.last
        self.samples = 0
        self.events = RunEvents(self, self._on_event)

    def _check_inputs(self) -> None:
        if all(sub.get_publisher_count() >= 1 for sub in self.inputs):
            self.pub = intra.publisher(self, JointState, STAMPED_COMMAND, self._rel)
            self._ready_timer.cancel()
            self.destroy_timer(self._ready_timer)
            self.get_logger().info(f'inputs matched: publishing {STAMPED_COMMAND}')

    def _build(self, cfg: dict[str, Any]) -> Any:
        """A core controller for ``cfg`` (raises FlexarmError naming the bad key)."""
        ctrl = self.scenario.build_controller(config=copy.deepcopy(cfg))
        ctrl.reset(1)
        return ctrl

    def _with(self, cfg: dict[str, Any]) -> Any:
        """The scenario with the controller mapping ``cfg``."""
        from dataclasses import replace
        data = dict(self.scenario.data)
        data['controller'] = {k: v for k, v in cfg.items() if k != 'estimator'}
        return replace(self.scenario, data=data)

    def _margin(self, cfg: dict[str, Any]) -> Any:
        """The command delay the loop of ``cfg`` tolerates on the scenario's plant."""
        from flexarm_core.deadline import delay_margin
        return delay_margin(self._with(cfg), d_max=MARGIN_D_MAX)

    def _on_event(self, event: dict[str, Any]) -> None:
        """A new run or a reset of the plant: start over at the arm's present position."""
        self.join.restart()
        self.ctrl.reset(1)
        self.gaps.reset()
        if self.payload is not None:
            self.ctrl.set_payload(self.payload)     # the estimate outlives a reset
        self._answer = None
        self.get_logger().info(f"plant {event['event']} (run {event['run']}): controller "
                               'state reset')

    def check(self, params: list[Any]) -> str | None:
        # on top of a change still waiting for its margin, if any (not to lose it)
        base = self._switch[1] if self._switch is not None else self.cfg
        new = dict(base)
        for p in params:
            if p.name in new:
                new[p.name] = p.value
        self._pending = None
        if new == base:
            return None
        try:
            self._pending = (new, self._build(new))
        except FlexarmError as exc:
            return str(exc)
        return None

    def apply(self, params: list[Any]) -> None:
        """Send the checked change's margin to the planner process; it takes effect later."""
        if self._pending is None:
            return
        new, fresh = self._pending
        self._pending = None
        if self._planner is None:
            self._planner = PlannerProcess()
        self._requests += 1
        self._switch = (self._requests, new, fresh)
        self._planner.submit_margin(self._requests, self._with(new), MARGIN_D_MAX)
        self.get_logger().info('new gains: in force once their delay margin is known '
                               '(computed beside the loop, which goes on meanwhile)')

    def _poll_margin(self) -> None:
        if self._planner is None:
            return
        for reply in self._planner.poll():
            self._on_margin(reply)

    def _on_margin(self, reply: Reply) -> None:
        if self._switch is None or reply.id != self._switch[0]:
            return                                   # superseded by a later change
        _, new, fresh = self._switch
        self._switch = None
        if reply.kind == 'ok':
            margin = reply.value
        else:                                        # the process died: found here, late
            self.get_logger().error(f'delay margin of the new gains not found beside the '
                                    f'loop ({reply.value}): computing it here')
            margin = self._margin(new)
        # the deadline first: a plant told of a shorter one lowers its limit before the
        # gains that need it drive
        if margin.samples != self.margin.samples:
            self.pub_deadline.publish(Int32(data=margin.samples))
            self.get_logger().info(margin.describe())
        self.margin = margin
        if hasattr(self.ctrl, 'configure') and hasattr(fresh, 'config') and \
                type(fresh) is type(self.ctrl):
            self.ctrl.configure(fresh.config)
            self.ctrl.inner.configure(fresh.inner.config)
        else:
            if self.payload is not None and hasattr(fresh, 'set_payload'):
                fresh.set_payload(self.payload)     # keep the estimate across a rebuild
            self.ctrl = fresh
            self.gaps.reset()                       # a fresh state: no history to bridge
        self.cfg = new
        # the last sample answered with the old gains: the new ones answer those after it
        self._gains_after = (stamp_ns(self._answer.header.stamp) * 1e-9
                             if self._answer is not None else None)
        self.get_logger().info('new gains in force')
        self._publish_status()

    def destroy_node(self) -> None:
        """End the planner process, if one was started, with the node."""
        if self._planner is not None:
            self._planner.close()
        super().destroy_node()

    def _report_samples(self) -> None:
        """``<node>: samples`` on /diagnostics: answered, bridged, restarts (WARN 2 s after)."""
        if self.gaps.restarts != self._restarted[0]:
            self._restarted = (self.gaps.restarts, time.monotonic())
            self.get_logger().warn(f'a gap of over {self.gaps.max_gap} samples without input: '
                                   'controller state restarted at the new sample')
        recent = time.monotonic() - self._restarted[1] < 2.0
        self.diag_samples.update('warn' if recent else 'ok',
                                 'controller state restarted after a gap' if recent else '',
                                 lambda: {'answered': self.samples, **self.gaps.counts()})

    def _publish_status(self) -> None:
        st = String()
        st.data = json.dumps({**self.ctrl.status(), 'tolerated_delay': self.margin.samples,
                              'gains_after_stamp': self._gains_after})
        self.pub_status.publish(st)

    def _on_payload(self, msg: Float64) -> None:
        p = float(msg.data)
        if not (math.isfinite(p) and 0.0 < p <= MAX_PAYLOAD):
            self.inputs_bad.bad('payload', f'payload {p} kg outside (0, {MAX_PAYLOAD:g}]')
            return
        self.payload = p
        self.ctrl.set_payload(self.payload)
        self._publish_status()

    def _old(self, topic: str, key: int) -> bool:
        """True (and counted) for a message stamped before the last sample answered."""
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

    def _on_ref(self, msg: JointState) -> None:
        key = stamp_ns(msg.header.stamp)
        if self._old('reference', key):
            return
        if self.events.key and msg.header.frame_id != self.events.key:
            # computed before the plant's last reset (the trajectory server has not
            # re-seeded yet): not used
            self.inputs_bad.bad('reference', 'from before the last reset (refused)')
            return
        r = self.inputs_bad.take_all('reference', 'r', *derivatives_from_message(msg))
        if r is not None:
            self._try(key, 'r', r)

    def _try(self, key: int, name: str, value: Any) -> None:
        if self.join.repeated(key):
            # a repeated sample (lockstep start): the same answer once, no second step
            if name == 'm' and self._answer is not None:
                self.pub.publish(self._answer)
            return
        sample = self.join.add(name, key, value)
        if sample is None or self.pub is None:
            return
        meas = Measurement(t=key * 1e-9, theta_m=np.array([sample['m']]),
                           g_coup=np.array([sample['g']]))
        volts = float(self.gaps.command(self.ctrl, meas, np.asarray(sample['r']))[0])
        if not math.isfinite(volts):
            # finite inputs gave a non-finite command (an overflowing loop): start the
            # controller afresh rather than keep a poisoned state, and send 0 V
            self.inputs_bad.bad(STAMPED_COMMAND, 'non-finite command computed: controller '
                                'state reset, 0 V sent')
            self.ctrl.reset(1)
            self.gaps.reset()
            volts = 0.0
        out = stamped_command(key, volts, self.events.key)
        self.pub.publish(out)
        self._answer = out
        self.samples += 1


def make_main(kind: str) -> Any:
    """Entry point factory for ``<kind>_controller`` (an alias of ``controller kind:=KIND``)."""
    def main(args: list[str] | None = None) -> int:
        return spin_node(lambda: ControllerNode(kind), args)
    main.__doc__ = f'Entry point of ``{kind}_controller``.'
    return main


def given_kind(argv: list[str]) -> str | None:
    """The ``kind`` start value of a command line: ``-p kind:=NAME`` or a params file's.

    Read from the ``--ros-args`` part as rcl reads it (the last value wins; a params file
    gives it under any node's ``ros__parameters``, as ``ros2 launch`` writes its
    ``{name: kind, value: ...}``), before any node exists: the node's name depends on it.
    """
    import yaml
    kind = None
    words = list(argv)
    ros = False
    for i, word in enumerate(words):
        if word == '--ros-args':
            ros = True
        elif word == '--':
            ros = False
        elif ros and word in ('-p', '--param') and i + 1 < len(words):
            name, _, value = words[i + 1].partition(':=')
            if name == 'kind' and value:
                kind = str(yaml.safe_load(value))
        elif ros and word == '--params-file' and i + 1 < len(words):
            try:
                data = yaml.safe_load(open(words[i + 1]).read()) or {}
            except (OSError, yaml.YAMLError):
                continue                          # rcl reports an unreadable file itself
            for section in (data.values() if isinstance(data, dict) else ()):
                params = section.get('ros__parameters') if isinstance(section, dict) else None
                if isinstance(params, dict) and 'kind' in params:
                    kind = str(params['kind'])
    return kind


def main(args: list[str] | None = None) -> int:
    """Entry point of ``controller``: any registered kind, ``-p kind:=NAME``."""
    import sys
    kind = given_kind(sys.argv if args is None else list(args))
    if kind is None:
        from flexarm_core.control.base import load_plugins
        print('error: kind: required, the controller kind, e.g. --ros-args -p kind:=robust '
              f'(one of {", ".join(sorted(load_plugins()))})', file=sys.stderr)
        return 2
    return spin_node(lambda: ControllerNode(kind), args)


open_loop_main = make_main('open_loop')
pid_main = make_main('pid')
robust_main = make_main('robust')
adaptive_main = make_main('adaptive')
wave_main = make_main('wave')
shaped_main = make_main('shaped')
lqr_main = make_main('lqr')
