"""Node plumbing shared by the flexarm nodes, by concern.

* :mod:`~flexarm_ros.common.messages`: stamps, QoS profiles, topic names, shared messages;
* :mod:`~flexarm_ros.common.node`: the node base (declared parameters with descriptors,
  timers, executors, ``main()``);
* :mod:`~flexarm_ros.common.inputs`: input checking (bad values held and counted), stamp
  joining, the run events;
* :mod:`~flexarm_ros.common.safety`: the command-publisher check, diagnostics, the e-stop
  and the command deadline.

Every name is importable from here too (``from flexarm_ros.common import StampJoin``).
"""

from flexarm_ros.common.inputs import (InputMonitor, RunEvents, StampJoin)
from flexarm_ros.common.messages import (applied_stamped, beam_markers, DEADLINE, LATCHED,
                                         NS_PER_S, read_command, read_joint, RUN_EVENTS,
                                         sample_of, SAMPLES_IN, SAMPLES_OUT, set_stamp, stamp_ns,
                                         STAMPED_COMMAND, stamped_command, to_stamp)
from flexarm_ros.common.node import (accept, declare_value, descriptor, end_nodes, finite,
                                     FlexarmNode,
                                     flush_publishers, freeze_startup_heap, make_executor,
                                     realtime_setup, refuse, spin_node, steady_timer)
from flexarm_ros.common.safety import (CommandDeadline, CommandPublisherCheck, Diagnostics, EStop)

__all__ = [
    'accept', 'applied_stamped', 'beam_markers', 'CommandDeadline', 'CommandPublisherCheck',
    'DEADLINE', 'declare_value', 'descriptor', 'Diagnostics', 'end_nodes', 'EStop', 'finite',
    'FlexarmNode',
    'flush_publishers', 'freeze_startup_heap', 'InputMonitor', 'LATCHED', 'make_executor',
    'NS_PER_S', 'read_command', 'read_joint', 'realtime_setup', 'refuse', 'RUN_EVENTS',
    'RunEvents', 'sample_of', 'SAMPLES_IN', 'SAMPLES_OUT', 'set_stamp', 'spin_node', 'stamp_ns',
    'STAMPED_COMMAND', 'stamped_command', 'StampJoin', 'steady_timer', 'to_stamp',
]
