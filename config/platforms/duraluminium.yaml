# Duraluminium rig (section 2.6.1, Tables 2.1-2.3), as tabulated.
name: duraluminium
description: Baldor motor with 50:1 Harmonic Drive and a 0.87 m duraluminium tube
source: Tables 2.1, 2.2, 2.3
actuator:
  inertia_side: link  # Table 2.3 values read as seen from the link (see docs/platforms.md)
  jm: 0.055           # kg m^2
  nu: 56.05e-3        # N m s
  km: 0.226           # N m/V
  nr: 50
  v_max: 9.64         # V
  coulomb: 0.0
link:
  youngs_modulus: 6.89e10   # Pa (Table 2.1)
  yield_strength: 1.45e8    # Pa (Table 2.1)
  iz: 1.858e-9              # m^4 (Table 2.2)
  length: 0.87              # m (Table 2.2; the text says 0.89)
  mass: 0.160               # kg (Table 2.2)
payload:
  nominal: 1.9
  min: 0.96
  max: 3.06
  inertia: 2.95e-4    # kg m^2 (Table 2.2)
sensors:
  encoder_resolution: 2.0e-4  # rad: 0.01 rad encoder accuracy on the motor side / 50
  gauge_factor: 2.1
  bridge_excitation: 2.0
  amplifier_gain: 1000.0
