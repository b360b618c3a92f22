# The second-order axes of second-order.yaml under the paper's wear, wander and drift plus random
# walks of the poles, the gain and the offset: change that no trend predicts (docs/experiment.md).
# No between-trial predictor can learn it (the law handed each next model without its random
# step is 6-10x the true-model law), so this machine runs with the within-trial correction,
# which sees each trial's plant while it runs (akf-ilc-sim --within-trial off: without it).
name: random-walk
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
  within_trial: {mode: inverse}   # for hold, trend and auto; see the top
axes:
  - name: X
    plant:
      numerator: [1.6e-4, 1.164e-4]   # poles 0.9324 and 0.6, zero -0.73, DC gain 0.0102 as the paper's X
      denominator: [1, -1.5324, 0.55944]
      offset: 0.0
      x0: 0.0
    variation:
      wear: 0.01
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
      random_walk: {a: 5.0e-4, b: 5.0e-3, offset: 5.0e-6}   # per-trial std: pole factor, gain factor, offset [m]
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 2, nb: 2}
    pid: {kp: 20, ki: 40, kd: 0}
  - name: Y
    plant:
      numerator: [1.7e-4, 1.24e-4]   # poles 0.9608 and 0.7, zero -0.73, DC gain 0.025 as the paper's Y
      denominator: [1, -1.6608, 0.67256]
      offset: 0.0
      x0: 0.02
    variation:
      wear: 0.01
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
      random_walk: {a: 5.0e-4, b: 5.0e-3, offset: 5.0e-6}   # per-trial std: pole factor, gain factor, offset [m]
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 2, nb: 2}
    pid: {kp: 20, ki: 40, kd: 0}
