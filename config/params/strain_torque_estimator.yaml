/**:
  ros__parameters:
    scenario: ""
    # gain (V per N m) and stiffness (N m/rad) default to the scenario's platform
    # (carbon-fibre rig: 7.9418 V per N m, c = 1.5865 N m/rad); set them for a real rig.
    offset: 0.0               # V, set by the ~/tare service
    tare_samples: 100
