# Identification experiment on the carbon-fibre arm (issue 16): twelve smooth motor moves
# of up to 0.13 rad between pseudo-random levels, each followed by 1.5 s in which the beam
# rings freely on the held hub, under the motor PD alone (open loop, no inversion).  Record
# it (or `flexarm simulate ... --bag`) and give the bag to `flexarm identify`.
name: identify_carbon
platform: carbon_fibre
model: {type: single_mass, damping: 0.0458}
sample_time: 0.002
duration: 25.0
reference: {type: identification, amplitude: 0.065, moves: 12, move_times: [0.15, 0.3, 0.6],
            rest: 1.5, t0: 0.5, seed: 0}
controller: {type: open_loop, inversion: none, a: 0.02, compensate_coupling: false}
noise: {strain_variance: 1.0e-5, seed: 3}
