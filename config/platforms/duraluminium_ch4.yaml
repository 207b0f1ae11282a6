# Duraluminium rig as chapter 4 simulates it: the natural frequencies it quotes
# (5.96 Hz at 1 kg, 2.66 Hz at 5 kg) need c = 3 E Iz / l ~ 1059 N m/rad (Table 2.2 gives 441),
# and its inner-loop gains (Kpm = 0.9158, Kvm = 0.0481 at a = 0.0278, Km = 0.226) need
# Jm = 1.60e-4 kg m^2 and nu = 6.37e-4 N m s on the motor side (Table 4.1's motor pole -3.995).
name: duraluminium_ch4
variant_of: duraluminium
description: Duraluminium rig with the stiffness and motor constants implied by chapter 4
source: Chapter 4 (Table 4.1, section 4.6) and Tables 2.1-2.3
actuator:
  jm: 1.60e-4         # kg m^2, motor side (implied by Kpm = Jm/(a^2 Km))
  nu: 6.37e-4         # N m s, motor side (implied by Kvm = 2 a Kpm - nu/Km)
  km: 0.226
  nr: 50
  v_max: 6.0          # V: VM of section 4.6
  coulomb: 0.0
link:
  youngs_modulus: 6.89e10
  yield_strength: 1.45e8
  iz: 4.457e-9              # m^4, effective: c = 3 E Iz / l = 1059 N m/rad
  length: 0.87
  mass: 0.160
payload:
  nominal: 3.0
  min: 1.0
  max: 5.0
  inertia: 0.0        # payload on a bearing in chapter 4's simulations
sensors:
  encoder_resolution: 2.0e-4
  gauge_factor: 2.1
  bridge_excitation: 2.0
  amplifier_gain: 1000.0
