# Third-order axes (X: the paper's pole and a damped pair; Y: three real poles), under the
# paper's wear, pole wander and drift (docs/experiment.md).
name: third-order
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
      numerator: [3.0e-5, 2.5e-5, 0.746e-5]   # pole 0.9324 and a pair |p| 0.9 at 4.8 Hz
      denominator: [1, -2.652006, 2.41336, -0.755244]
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
    model: {na: 3, nb: 3}
    pid: {kp: 20, ki: 40, kd: 0}
  - name: Y
    plant:
      numerator: [5.0e-5, 3.5e-5, 1.3e-5]   # poles 0.9608, 0.8 and 0.5
      denominator: [1, -2.2608, 1.64904, -0.38432]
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
    model: {na: 3, nb: 3}
    pid: {kp: 20, ki: 40, kd: 0}
