# Robustness (spec section 9): the paper's poles and gains times a resonance at 8 Hz (poles 0.93,
# zeros at 10 Hz, 0.9; 1.7x at 7.6 Hz, unit DC gain) that the first-order model does not have.
name: unmodelled-resonance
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
      numerator: [0.000458954, -0.000668343, 0.000371753]   # the paper's X times the resonance
      denominator: [1.0, -2.56233, 2.38465, -0.806433]
      offset: 0.0
      x0: 0.0
    variation:
      wear: 0.01                  # b_i = b_0 (1 - wear i)
      pole_amplitude: 0.01        # a_i = a_0 (1 + amp sin(2 pi i / period))
      pole_period: 50
      drift: 5.0e-5               # o_i = o_0 + drift i [m]
    noise:
      process_std: 2.0e-6
      measurement_std: 5.0e-6
      encoder_step: 1.0e-6
    model: {na: 1, nb: 1, numerator: [0.000691], denominator: [1, -0.9324]}
    pid: {kp: 150, ki: 300, kd: 0}
  - name: Y
    plant:
      numerator: [0.000650905, -0.000947867, 0.000527233]
      denominator: [1.0, -2.59073, 2.43094, -0.830996]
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
    model: {na: 1, nb: 1, numerator: [0.000980], denominator: [1, -0.9608]}
    pid: {kp: 120, ki: 200, kd: 0}
