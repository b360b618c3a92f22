# Robustness (spec section 9): a milder resonance than unmodelled-resonance.yaml, at 12 Hz (poles
# 0.85, zeros at 14 Hz, 0.8; 1.32x at 10.8 Hz, unit DC gain), that the first-order model lacks.
name: resonance-mild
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
      numerator: [0.000538488007, -0.000549192278, 0.000344632325]   # the paper's X times the resonance
      denominator: [1, -2.17164667, 1.87797359, -0.673659]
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
      numerator: [0.000763702239, -0.000778883405, 0.000488769433]
      denominator: [1, -2.20004667, 1.9131682, -0.694178]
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
