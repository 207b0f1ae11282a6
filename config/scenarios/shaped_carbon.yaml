# Input shaping (the peer of the thesis' controllers): the motor PD on a ZVD-shaped
# reference, the shaper designed for the closed-loop mode of the carbon-fibre arm at its
# nominal payload; the (9, 1600) trajectory of chapter 3, 1 rad in 1 s.
name: shaped_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller: {type: shaped, shaper: zvd, a: 0.02, compensate_coupling: true, km: thesis}
noise: {strain_std: 0.001, seed: 4}
