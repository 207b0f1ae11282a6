# Chapter 6 force waves on the linear carbon-fibre arm as a 2 ms digital loop: 1 rad launched
# as a 1 rad/s ramp.
name: wave_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: ramp, target: 1.0, slope: 1.0, t0: 0.1}
controller: {type: wave, mode: force, a: 0.02, compensate_coupling: true, km: thesis}
noise: {strain_std: 0.001, seed: 4}
