# The robust strain-feedback loop (chapter 4) as a 2 ms digital loop on the carbon-fibre arm:
# 1 rad in 1 s on the (9, 1600) trajectory, reference part from the analytic derivatives
# (Fig. 4.16).  The gains suit the nominal payload; the digital loop's margin is small and it
# degrades for heavy payloads (docs/chapter4.md, "Digital implementation").
name: robust_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller: {type: robust, a: 0.02, beta: 0.026, mu: 0.6, compensate_coupling: true, km: thesis}
noise: {strain_std: 0.0002, seed: 3}
