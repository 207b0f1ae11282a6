# Composite rig with the carbon-fibre link (thesis section 2.6.2, Tables 2.4 and 2.5).
name: carbon_fibre
description: Harmonic Drive RH-8D motor (Table 2.4) with a 0.7 m carbon-fibre rod (Table 2.5)
source: Tables 2.4, 2.5
actuator:
  jm: 6.873e-5        # kg m^2, motor side (Table 2.4)
  nu: 1.041e-3        # N m s, motor side (Table 2.4)
  km: 0.21            # N m/V (Table 2.4)
  km_thesis: 0.226    # N m/V: the value that reproduces the gains of chapters 3 and 5
  nr: 50              # gear ratio
  v_max: 2.0          # V, command range used in chapters 3 and 5
  coulomb: 0.0        # N m motor side; the thesis assumes it compensated (2.3)
link:
  youngs_modulus: 122.7e9   # Pa
  iz: 3.017e-12             # m^4 -> solid rod of 2.80 mm diameter
  length: 0.7               # m
  density: 1600.0           # kg/m^3, typical carbon/epoxy; not tabulated -> m_b = 6.9 g
payload:
  nominal: 0.06082    # kg
  min: 0.02134
  max: 0.19992
  inertia: 0.0        # bearing at the tip: no payload rotary inertia
sensors:
  encoder_resolution: 7.0e-5   # rad at the gear output (section 2.6.2 text)
  gauge_factor: 2.1            # KYOWA KFRP-5-120-C1-1
  bridge_excitation: 2.0       # V
  amplifier_gain: 1000.0       # KYOWA DPM-602A
