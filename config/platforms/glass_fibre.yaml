# Composite rig with the 1 m glass-fibre link (section 2.6.2, Tables 2.4 and 2.6):
# deflects beyond the 0.2 rad linear limit; identified nonlinear model (2.67).
name: glass_fibre
description: Harmonic Drive RH-8D motor (Table 2.4) with a 1 m glass-fibre rod (Table 2.6)
source: Tables 2.4, 2.6
actuator:
  jm: 6.873e-5
  nu: 1.041e-3
  km: 0.21
  km_thesis: 0.226
  nr: 50
  v_max: 2.0
  coulomb: 0.0
link:
  youngs_modulus: 39.0e9    # Pa
  iz: 3.976e-12             # m^4 -> solid rod of 2.99 mm diameter
  length: 1.0               # m
  density: 2000.0           # kg/m^3, typical glass/epoxy; not tabulated -> m_b = 14 g
payload:
  nominal: 0.04376
  min: 0.04376
  max: 0.101
  inertia: 0.0
sensors:
  encoder_resolution: 7.0e-5
  gauge_factor: 2.1
  bridge_excitation: 2.0
  amplifier_gain: 1000.0
nonlinear:                  # Table 2.6, identified with the nominal 43.76 g payload
  alpha: 8.7907             # 1/s^2
  beta: 0.5139              # 1/(s^2 rad^2)
  xi: 0.0458                # 1/s
  gamma: 0.4462             # -
