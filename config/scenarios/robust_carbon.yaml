# The robust strain-feedback loop (chapter 4) as a 2 ms digital loop on the carbon-fibre arm:
# 1 rad in 1.5 s on the (4, 800) trajectory, reference part from the analytic derivatives
# (Fig. 4.16).  beta - a = 10 ms keeps the digital loop stable (docs/chapter4.md).
name: robust_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: polynomial, target: 1.0, tf: 1.5, alpha: 4.0, delta: 800.0, t0: 0.1}
controller: {type: robust, a: 0.03, beta: 0.04, mu: 0.85, compensate_coupling: true, km: thesis}
noise: {strain_std: 0.0002, seed: 3}
