"""container: the control loop's nodes in one process, as ros2_control runs its loop.

ros2_control's controller manager runs the hardware interface and the controllers in one
process, one cycle per period; a component container does the same for composable nodes.
This executable does it for the flexarm graph: it reads a launch file (``launch_file``,
with its ``launch_arguments`` as ``name:=value`` strings), builds every flexarm node of it
in this process, each a named node with its own parameters, services, topics and remaps
(visible to ``ros2 node``, ``ros2 param``, ``ros2 topic`` and the recorder as across
processes), and spins them in one executor.  Per-sample topics between them are handed
over in the process (:mod:`flexarm_ros.graph.intra`, rclcpp's intra-process delivery;
``intra_process: false`` sends everything through DDS); a subscriber outside the process
still gets every message over DDS.  The plant (``plant_sim``) drives the loop when it is
one of the nodes; the bridge runs its own reader thread.

    ros2 launch flexarm_ros sim_container.launch.yaml controller:=robust
    ros2 run flexarm_ros container --ros-args -p launch_file:=.../sim.launch.yaml
        -p "launch_arguments:=['controller:=pid', 'mode:=realtime']"
        (one command line)

``flexarm launch FILE --single-process`` runs the same in the launcher's process.
"""

from __future__ import annotations

from typing import Any, Sequence

from flexarm_core.errors import ConfigError
from flexarm_ros.common import declare_value, FlexarmNode


class Container(FlexarmNode):
    """The container's own node: which launch file's nodes it runs, with which arguments."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('container', **kwargs)
        self.launch_file = declare_value(self, 'launch_file', '', 'the launch YAML whose '
                                         'flexarm nodes run here', read_only=True)
        given = declare_value(self, 'launch_arguments', [''], "its arguments, 'name:=value' "
                              'each', read_only=True)
        self.intra_process = declare_value(self, 'intra_process', True, 'hand per-sample '
                                           'messages over in the process (false: all '
                                           'through DDS)', read_only=True)
        self.declared()
        pairs = [a for a in given if a]
        bad = [a for a in pairs if ':=' not in a]
        if bad:
            raise ConfigError(f"each must be 'name:=value', got {bad[0]!r}",
                              key='launch_arguments')
        self.arguments = dict(a.split(':=', 1) for a in pairs)

    def plan(self) -> Any:
        """The launch file's plan with the arguments (ConfigError naming what is wrong)."""
        from flexarm_ros.graph.launch_file import load_launch
        if not self.launch_file:
            raise ConfigError('required: the launch file whose nodes to run',
                              key='launch_file')
        return load_launch(self.launch_file, self.arguments)


def node_of(spec: Any) -> Any:
    """Build the node of one launch ``NodeSpec`` (its own ``--ros-args``) in this process."""
    from flexarm_ros.nodes import EXECUTABLES, node_factory
    if spec.pkg != 'flexarm_ros' or spec.executable not in EXECUTABLES or \
            spec.executable == 'container':
        raise ConfigError(f'a container runs flexarm_ros nodes only, not '
                          f'{spec.pkg}/{spec.executable}')
    # its own arguments only: the container's (its launch_file, a namespace remap) are not
    # the nodes'
    kw: dict[str, Any] = {'cli_args': spec.ros_arguments(), 'use_global_arguments': False}
    if spec.executable == 'controller':
        kind = dict(spec.params).get('kind')
        if kind is None:
            raise ConfigError(f'{spec.label}: the controller needs its kind parameter',
                              key='kind')
        kw['kind'] = str(kind)
    return node_factory(spec.executable)(**kw)


def run_nodes(specs: Sequence[Any], intra_process: bool = True,
              executor: Any = None) -> int:
    """Build the nodes of ``specs`` in this process and spin them in one executor.

    rclpy must be initialised.  ``executor``: one that already spins other nodes (the
    container's own), else a new one.  Returns when the plant's run ends (a plant among
    them), or on shutdown (a signal); every node built here is destroyed.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from flexarm_ros.common import end_nodes, freeze_startup_heap, make_executor
    from flexarm_ros.graph import intra
    from flexarm_ros.nodes import plant_sim
    nodes: list[Any] = []
    if intra_process:
        intra.enable()
    try:
        if executor is None:
            executor = make_executor()
        plant = None
        for spec in specs:
            node = node_of(spec)
            nodes.append(node)
            executor.add_node(node)
            if spec.executable == 'plant_sim':
                plant = node
        freeze_startup_heap()
        if plant is None:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            plant_sim.run_loop(plant, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # a signal shut the context down while a node was mid-sample (rclpy's handler):
        # the run is over; anything else is a fault
        if rclpy.ok():
            raise
    finally:
        end_nodes(nodes)
        intra.disable()
    return 0


def _serve(own: Container, executor: Any) -> None:
    """The container's loop: its launch file's nodes, beside its own node."""
    plan = own.plan()
    own.get_logger().info(f'{len(plan.nodes)} nodes of {plan.path.name} in this process: '
                          + ', '.join(n.label for n in plan.nodes))
    run_nodes(plan.nodes, own.intra_process, executor)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``container``."""
    from flexarm_ros.common import spin_node
    return spin_node(Container, args, _serve)
