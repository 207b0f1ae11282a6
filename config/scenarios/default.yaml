# Default scenario: carbon-fibre arm, nominal payload, 1 rad ramp in 1 s on the motor
# reference through the motor PD inner loop alone (a = 0.02 s, thesis Km).
name: default
platform: carbon_fibre
payload: 0.06082
model: {type: single_mass}
sample_time: 0.002
duration: 3.0
reference: {type: ramp, target: 1.0, slope: 1.0, t0: 0.1}
controller: {type: motor_pd, a: 0.02, km: thesis, compensate_coupling: true}
noise: {strain_std: 0.0, seed: 0}
