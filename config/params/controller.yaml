# controller (any kind: -p kind:=NAME): the parameters sim.launch.yaml and rig.launch.yaml
# load for it before their arguments (which win over these).  Also: ros2 run flexarm_ros
# controller --ros-args -p kind:=robust --params-file THIS.  The gains come from the
# scenario (or the kind's defaults); set them here to override, per kind in
# config/params/<kind>_controller.yaml.
/**:
  ros__parameters:
    cpu_affinity: ''           # e.g. '1': pin the node's threads to CPU 1
