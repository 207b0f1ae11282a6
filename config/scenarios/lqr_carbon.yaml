# LQR with a steady-state Kalman filter (the peer of the thesis' controllers, as in the
# Quanser flexible-link labs), designed on the single-mass model at the nominal payload;
# the (9, 1600) trajectory of chapter 3, 1 rad in 1 s.
name: lqr_carbon
platform: carbon_fibre
km: thesis
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: polynomial, target: 1.0, tf: 1.0, alpha: 9.0, delta: 1600.0, t0: 0.1}
controller: {type: lqr, km: thesis}
noise: {strain_std: 0.001, seed: 4}
