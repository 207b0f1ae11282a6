# Chapter 6 (Fig. 6.15): force-based waves on the nonlinear glass-fibre arm (2.67), relative
# damping, 1 rad launched as a ramp of slope 0.5 rad/s (the launch wave is half of it).
name: ch6_force_waves
platform: glass_fibre
km: thesis
payload: 0.04376
model: {type: nonlinear, damping_mode: relative}
sample_time: 0.002
duration: 20.0
reference: {type: ramp, target: 1.0, slope: 0.5}
controller: {type: wave, mode: force, a: 0.02, compensate_coupling: true}
