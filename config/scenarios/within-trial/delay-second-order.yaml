# Robustness (spec section 9): second-order.yaml's axes with a one-sample input delay that their
# second-order model does not have (a drive that applies the command one SYNC late).
name: delay-second-order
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
      numerator: [1.6e-4, 1.164e-4]   # poles 0.9324 and 0.6, zero -0.73, DC gain 0.0102 as the paper's X
      denominator: [1, -1.5324, 0.55944]
      offset: 0.0
      x0: 0.0
      delay: 1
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
      numerator: [1.7e-4, 1.24e-4]   # poles 0.9608 and 0.7, zero -0.73, DC gain 0.025 as the paper's Y
      denominator: [1, -1.6608, 0.67256]
      offset: 0.0
      x0: 0.02
      delay: 1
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
