# Two axes as a CiA 402 drive in cyclic synchronous position mode (csp) shows them to the master:
# each plant is the drive's closed position loop, from the target position 0x607A to the position
# actual value 0x6064, with unit static gain (a servo loop with integral action). X: a 3.5 Hz
# loop (pole 0.8), Y: a 4.6 Hz loop (pole 0.75). The machine changes as the paper's does, more
# gently in gain: the loop's gain wears 0.2 % a trial, its pole wanders 1 % over 50 trials (the
# load), and the encoder drifts 50 um a trial. The learned input is the set-point trajectory.
name: csp-servo
trials: 50
seed: 1
trial:
  samples: 200
  period: 0.01
  reference: paper
learning:
  q: 1000
  rho: 1.0e-3
  solver: riccati
  error_source: measured
axes:
  - name: X
    plant:
      numerator: [0.2]            # Gx(z) = 0.2 / (z - 0.8): static gain 1
      denominator: [1, -0.8]
      offset: 0.0
      x0: 0.0
    variation:
      wear: 0.002
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 0.5, ki: 5, kd: 0}
  - name: Y
    plant:
      numerator: [0.25]           # Gy(z) = 0.25 / (z - 0.75): static gain 1
      denominator: [1, -0.75]
      offset: 0.0
      x0: 0.02
    variation:
      wear: 0.002
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 0.5, ki: 5, kd: 0}
