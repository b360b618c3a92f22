# The paper's first-order axes under strong change (the issue's and spec section 9's "strong"
# plant): wear 1 %/trial, the pole wandering 2 % with a 20-trial period, drift 100 um/trial, random
# walks of the pole, the gain and the offset, and twice the paper's noise.
name: random-walk-first-order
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
    variation:
      wear: 0.01                  # b_i = b_0 (1 - wear i)
      pole_amplitude: 0.02        # a_i = a_0 (1 + amp sin(2 pi i / period))
      pole_period: 20
      drift: 1.0e-4               # o_i = o_0 + drift i [m]
      random_walk: {a: 1.0e-3, b: 1.0e-2, offset: 1.0e-5}   # per-trial std (relative, m)
    noise:
      process_std: 4.0e-6
      measurement_std: 1.0e-5
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 150, ki: 300, kd: 0}
  - name: Y
    plant:
      numerator: [0.000980]       # Gy(z) = 0.000980 / (z - 0.9608)
      denominator: [1, -0.9608]
      offset: 0.0
      x0: 0.02
    variation:
      wear: 0.01
      pole_amplitude: 0.02
      pole_period: 20
      drift: 1.0e-4
      random_walk: {a: 1.0e-3, b: 1.0e-2, offset: 1.0e-5}
    noise:
      process_std: 4.0e-6
      measurement_std: 1.0e-5
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1}
    pid: {kp: 120, ki: 200, kd: 0}
