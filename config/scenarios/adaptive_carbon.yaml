# Chapter 5 adaptive PD on the carbon-fibre arm: 1 rad in 1 s, gains from Table 5.6 once the
# payload estimate is accepted.  In the ROS graph the estimate comes from payload_estimator.
name: adaptive_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 4.0
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller:
  type: adaptive
  a: 0.02
  compensate_coupling: true
  km: thesis
  tau: 0.05                 # s, derivative filter on the noisy tip estimate
  estimator: {model: single_mass, wf: 10.0}
noise: {strain_variance: 1.0e-5, seed: 2}
