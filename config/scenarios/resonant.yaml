# Axes with a lightly damped resonant pair (a compliant belt or a long ball screw), under the
# paper's wear, pole wander and drift (docs/experiment.md).
name: resonant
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
      numerator: [2.0e-4, 1.604e-4]   # a lightly damped pair: |p| 0.97 at 3 Hz (damping 0.16)
      denominator: [1, -1.905637, 0.9409]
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
    model: {na: 2, nb: 2}
    pid: {kp: 20, ki: 40, kd: 0}
  - name: Y
    plant:
      numerator: [1.3e-3, 1.108e-3]   # a lightly damped pair: |p| 0.98 at 5 Hz (damping 0.064)
      denominator: [1, -1.864071, 0.9604]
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
    model: {na: 2, nb: 2}
    pid: {kp: 20, ki: 40, kd: 0}
