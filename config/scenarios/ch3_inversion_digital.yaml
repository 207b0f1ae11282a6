# Chapter 3 open-loop system inversion as the digital 2 ms loop of the ROS graph.
name: ch3_inversion_digital
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 2.0
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller: {type: open_loop, inversion: system, a: 0.00888, compensate_coupling: true, km: thesis}
noise: {strain_std: 0.001, seed: 3}
