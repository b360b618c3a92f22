# The paper's axes and variation, but the controller's nominal model is wrong: X's gain 30 %
# low and its pole 2 % high, Y's gain 25 % high and its pole 2 % low (docs/experiment.md).
name: wrong-model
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
      numerator: [0.000691]   # the paper's Gx
      denominator: [1, -0.9324]
      offset: 0.0
      x0: 0.0
    variation:
      wear: 0.01
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1, numerator: [0.0004837], denominator: [1, -0.951048]}  # gain 0.7 b, pole 1.02 a
    pid: {kp: 150, ki: 300, kd: 0}
  - name: Y
    plant:
      numerator: [0.000980]   # the paper's Gy
      denominator: [1, -0.9608]
      offset: 0.0
      x0: 0.02
    variation:
      wear: 0.01
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1, numerator: [0.001225], denominator: [1, -0.941584]}  # gain 1.25 b, pole 0.98 a
    pid: {kp: 120, ki: 200, kd: 0}
