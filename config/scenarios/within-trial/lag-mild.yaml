# Robustness (spec section 9): a milder actuator lag than lag.yaml, ua(k) = c ua(k-1) + (1 - c) u(k),
# c = 0.3: the check must judge a plant that is only a little off the model.
name: lag-mild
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
      actuator_lag: 0.3
    variation:
      wear: 0.01                  # b_i = b_0 (1 - wear i)
      pole_amplitude: 0.01        # a_i = a_0 (1 + amp sin(2 pi i / period))
      pole_period: 50
      drift: 5.0e-5               # o_i = o_0 + drift i [m]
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
      actuator_lag: 0.3
    variation:
      wear: 0.01
      pole_amplitude: 0.01
      pole_period: 50
      drift: 5.0e-5
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 120, ki: 200, kd: 0}
