# hardware_bridge: the rig (or `flexarm rig-emulator`) behind the flexarm topics.
# Physical constants (encoder_resolution, v_max, sample_time) are read-only at run time.
/**:
  ros__parameters:
    port: tcp://127.0.0.1:5600      # or a serial device, e.g. /dev/ttyUSB0
    baud: 921600
    sample_time: 0.002              # s
    encoder_resolution: 7.0e-5      # rad per count, link side (carbon-fibre rig)
    v_max: 2.0                      # V
    watchdog_timeout: 0.05          # s without a command -> 0 V
