"""The node base: declared parameters with descriptors, timers, executors, main()."""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from flexarm_core.errors import FlexarmError


def descriptor(description: str, lo: float | None = None, hi: float | None = None,
               read_only: bool = False, integer: bool = False) -> ParameterDescriptor:
    """ParameterDescriptor with a range when bounds are given."""
    d = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None and hi is not None:
        if integer:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


def declare_value(node: Node, name: str, value: Any, description: str,
                  lo: float | None = None, hi: float | None = None,
                  read_only: bool = False) -> Any:
    """Declare ``name`` with a descriptor; returns the (possibly overridden) value."""
    overrides = getattr(node, '_parameter_overrides', {})
    given = overrides.get(name)
    if given is not None and isinstance(value, float) and not isinstance(value, bool):
        from rclpy.parameter import Parameter
        if given.type_ == Parameter.Type.INTEGER:      # `duration:=2`: a double, as meant
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))
    if isinstance(value, bool):
        desc = descriptor(description, read_only=read_only)
        desc.type = ParameterType.PARAMETER_BOOL
    elif isinstance(value, int):
        desc = descriptor(description, lo, hi, read_only, integer=True)
    elif isinstance(value, float):
        desc = descriptor(description, lo, hi, read_only)
    else:
        desc = descriptor(description, read_only=read_only)
    return node.declare_parameter(name, value, desc).value


def steady_timer(node: Node, period: float, callback: Callable[[], None]) -> Any:
    """A timer on the steady clock, whatever ``use_sim_time`` says.

    A timer on ROS time does not fire before the first ``/clock``; the start handshake
    (controllers offering ``motor_command``, the plant publishing ``/clock`` only once a
    command publisher is matched) and the watchdogs must not wait on it.
    """
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def refuse(reason: str) -> SetParametersResult:
    """A refused parameter change with its reason."""
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    """An accepted parameter change."""
    return SetParametersResult(successful=True)


def finite(x: float) -> bool:
    """True for a finite float."""
    return isinstance(x, (int, float)) and math.isfinite(x)


def make_executor() -> Any:
    """The executor the nodes spin in.

    rclpy's EventsExecutor when available (2x the loop rate here, ROS-NOTES), else the
    SingleThreadedExecutor; ``FLEXARM_EXECUTOR=single`` forces the latter.  Always spun with
    a finite timeout (an EventsExecutor spun without one never returns).
    """
    import os
    if os.environ.get('FLEXARM_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def freeze_startup_heap() -> int:
    """Move every object made so far out of the garbage collector's reach (``gc.freeze``).

    A node's process holds about 80,000 tracked objects once rclpy, numpy, scipy,
    python-control and the core are imported; a full collection of them took 22-53 ms here
    (11-26 samples at 500 Hz), and CPython runs one whenever the objects that survived
    collections grow by a quarter: a stall no realtime priority prevents.  Called once the
    node is built, before its loop: later full collections scan only what the loop made
    since (a full collection after the freeze: about 1 microsecond).  Nothing is leaked:
    frozen objects are only no longer scanned for cycles.  ``FLEXARM_GC_FREEZE=0`` leaves
    the collector as it is (for benchmarks/bench_graph.py's comparison).  Returns the
    number of objects frozen.
    """
    import gc
    import os
    if os.environ.get('FLEXARM_GC_FREEZE', '1') == '0':
        return 0
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


def flush_publishers(nodes: Sequence[Node], timeout: float = 3.0) -> bool:
    """Wait for the readers' acknowledgments.

    Before a node goes: wait until the reliable readers acknowledged what its publishers
    sent (rclpy's ``wait_for_all_acked``), ``timeout`` s for all of them together.

    A node that ends right after its last publication (the plant at the end of a lockstep
    run) would otherwise take its last samples with it from a reader that lags (a recorder
    in another process).  Readers acknowledge on the writer's heartbeat, so this can take up
    to a heartbeat period (Fast DDS: 3 s; 1.5-2.2 s measured for joint_states).  Returns
    False on timeout or when the context is already shut down.
    """
    end = time.monotonic() + timeout
    for node in nodes:
        for pub in list(node.publishers):
            left = end - time.monotonic()
            if left <= 0:
                return False
            try:
                if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                    return False
            except Exception:           # the context is gone (SIGINT, SIGTERM): nothing to do
                return False
    return True


def spin_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None,
              loop: Callable[[Node, SingleThreadedExecutor], None] | None = None) -> int:
    """The ros2/demos main(): init, spin, catch Ctrl-C/shutdown, destroy, try_shutdown."""
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        executor = make_executor()
        executor.add_node(node)
        freeze_startup_heap()
        if loop is not None:
            loop(node, executor)
        else:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # a SIGINT that lands inside a callback called from the EventsExecutor's C++ code
        # comes out as pybind's "Unable to convert call argument": a shutdown all the same
        if rclpy.ok():
            raise
    except FlexarmError as exc:            # a refused start value: say why, no traceback
        import sys
        print(f'error: {exc}', file=sys.stderr)
        return 2
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        import sys                          # a start value of the wrong type or range
        print(f'error: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            end_nodes([node])
        rclpy.try_shutdown()
    return 0


def end_nodes(nodes: Sequence[Node]) -> None:
    """Flush their publishers (while the context lives), ``close()`` and destroy each node."""
    if rclpy.ok():
        flush_publishers(nodes)
    for node in nodes:
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        node.destroy_node()


class FlexarmNode(Node):
    """A node whose parameters behave as ``ros2 param`` users expect.

    Every change is checked in the on-set callback (``check(params) -> reason | None``
    of the subclass, building the core configuration where one exists) before anything
    is applied, and applied in the post-set callback (``apply(params)``): a refused change
    leaves nothing behind.  A name the node does not declare is refused with the names it
    does (rclpy's own refusal reads ``undeclared parameter(s): []``).
    """

    def __init__(self, name: str, **kwargs: Any) -> None:
        kwargs.setdefault('allow_undeclared_parameters', True)
        super().__init__(name, **kwargs)
        self._declared_done = False
        self.add_on_set_parameters_callback(self._on_set_checked)
        self.add_post_set_parameters_callback(self._on_set_applied)

    def declared(self) -> None:
        """Call once every parameter is declared.

        The start values (overrides, params files) pass :meth:`check` or the node is not
        built; from then on, unknown names are refused.
        """
        from flexarm_core.errors import ConfigError
        reason = self.check([self.get_parameter(n) for n in self._parameters])
        if reason:
            raise ConfigError(f'{self.get_fully_qualified_name()}: {reason}')
        self._declared_done = True

    def check(self, params: list[Any]) -> str | None:
        """The reason to refuse ``params`` (a change of declared parameters), or None."""
        return None

    def apply(self, params: list[Any]) -> None:
        """Apply an accepted change."""

    def _on_set_checked(self, params: list[Any]) -> SetParametersResult:
        if not self._declared_done:
            return accept()                        # declarations at construction
        unknown = [p.name for p in params if not self.has_parameter(p.name)]
        if unknown:
            names = ', '.join(sorted(self._parameters))
            return refuse(f'{self.get_fully_qualified_name()} has no parameter '
                          f'{", ".join(unknown)} (it has: {names})')
        reason = self.check(params)
        return refuse(reason) if reason else accept()

    def _on_set_applied(self, params: list[Any]) -> None:
        if self._declared_done:
            self.apply(params)


def realtime_setup(node: Node, owner: bool = False) -> None:
    """Declare ``realtime_priority`` and ``cpu_affinity`` and apply them to the process.

    ``realtime_priority`` > 0 puts every thread of the process (the executor's and the DDS
    threads) under SCHED_FIFO at that priority (``os.sched_setscheduler``, as ros2_control's
    controller manager does); ``cpu_affinity`` (e.g. ``'1'`` or ``'0,1'``) pins them.  Where
    the system refuses (no privilege, no RT budget), the node runs on at the normal priority
    and says so: a warning from the loop's ``owner`` (the plant or the bridge: one per
    launch, every node of which is refused alike), an info line from the others.
    """
    import os
    prio = declare_value(node, 'realtime_priority', 0, "SCHED_FIFO priority of the node's "
                         'threads (1-98); 0 = normal scheduling', 0, 98, read_only=True)
    cpus = declare_value(node, 'cpu_affinity', '', "CPUs for the node's threads, e.g. '1' or "
                         "'0,1'; empty = any", read_only=True)
    tids = [int(t) for t in os.listdir('/proc/self/task')] if os.path.isdir(
        '/proc/self/task') else [0]
    if cpus:
        try:
            want = {int(c) for c in str(cpus).split(',') if c.strip()}
            for tid in tids:
                os.sched_setaffinity(tid, want)
            node.get_logger().info(f'threads pinned to CPUs {sorted(want)}')
        except (ValueError, OSError) as exc:
            node.get_logger().warn(f'cpu_affinity {cpus!r} not applied: {exc}')
    if prio > 0:
        try:
            # plain SCHED_FIFO: the threads DDS creates later inherit it (with
            # SCHED_RESET_ON_FORK they started at SCHED_OTHER: bench_graph's answers of
            # their own sample fell from 99.5 % to 92 %); the planner process is started
            # from a thread set to SCHED_OTHER for the fork (planner.normal_policy)
            for tid in tids:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(int(prio)))
            node.get_logger().info(f'{len(tids)} threads at SCHED_FIFO priority {prio}')
        except (OSError, AttributeError) as exc:
            say = node.get_logger().warn if owner else node.get_logger().info
            say(f'realtime_priority {prio} refused by the system ({exc}): running at the '
                'normal priority' + (' (the other nodes of the launch too)' if owner else ''))
