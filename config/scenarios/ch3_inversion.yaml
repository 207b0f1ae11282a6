# Chapter 3 (Figs. 3.12-3.14): the (alphaM, deltaM) = (9, 1600) trajectory, 1 rad in 1 s,
# played open loop through the motor PD (a = 0.00888 s, coupling torque compensated) with
# system inversion (3.8) on the single-mass carbon-fibre arm.  The analog inner loop and the
# exact hold reproduce the thesis' continuous-time simulation (tracking error < 2e-5 rad).
name: ch3_inversion
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 2.0
hold: exact
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller:
  type: open_loop
  inversion: system
  a: 0.00888
  compensate_coupling: true
  inner_loop: analog
sensors: {encoder: false}
