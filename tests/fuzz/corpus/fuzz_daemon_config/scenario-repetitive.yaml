# The same two axes with nothing changing from trial to trial but the noise (spec section 2):
# the case where predicting a trend can only hurt.
name: repetitive
trials: 50
seed: 1
trial:
  samples: 200        # N; T = N * period = 2 s
  period: 0.01        # Ts [s]
  reference: paper    # the paper's profile, or a CSV file (k = 0..N rows, one column per axis)
learning:
  q: 1000             # Q = q I
  rho: 1.0e-3         # R = rho I
  solver: riccati     # riccati (O(N)) or dense (O(N^3))
  error_source: measured
axes:
  - name: X
    plant:
      numerator: [0.000691]       # Gx(z) = 0.000691 / (z - 0.9324)
      denominator: [1, -0.9324]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0, pole_amplitude: 0, drift: 0}
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 150, ki: 300, kd: 0}
  - name: Y
    plant:
      numerator: [0.000980]       # Gy(z) = 0.000980 / (z - 0.9608)
      denominator: [1, -0.9608]
      offset: 0.0
      x0: 0.02
    variation: {wear: 0, pole_amplitude: 0, drift: 0}
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 120, ki: 200, kd: 0}
