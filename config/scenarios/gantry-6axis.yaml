# A six-axis gantry at 1 kHz (Ts = 1 ms, N = 500: 0.5 s a trial): a dual-drive X (X1, X2: one
# drive on each side, slightly different), Y and Z, and two rotary axes A and B. Every axis
# changes as the paper's do, more slowly in gain (0.1 % a trial, so that a run of hundreds of
# trials, as tools/latency-bench --axes 6 makes, keeps a usable plant): the pole wanders 1 % over
# 50 trials and the encoder drifts 10 um a trial. Reference: gantry-6axis.csv.
name: gantry-6axis
trials: 50
seed: 1
trial:
  samples: 500
  period: 0.001
  reference: gantry-6axis.csv
learning:
  q: 1000
  rho: 1.0e-3
  solver: riccati
  error_source: measured
axes:
  - name: X1
    plant:
      numerator: [0.000691]       # the paper's X
      denominator: [1, -0.9324]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 150, ki: 300, kd: 0}
  - name: X2
    plant:
      numerator: [0.000705]       # the other side: a little more gain, a faster pole
      denominator: [1, -0.9310]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 150, ki: 300, kd: 0}
  - name: Y
    plant:
      numerator: [0.000980]       # the paper's Y
      denominator: [1, -0.9608]
      offset: 0.0
      x0: 0.02
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 120, ki: 200, kd: 0}
  - name: Z
    plant:
      numerator: [0.00150]        # static gain 0.03 m per command unit
      denominator: [1, -0.95]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 60, ki: 120, kd: 0}
  - name: A
    plant:
      numerator: [0.00200]        # static gain 0.02 rad per command unit
      denominator: [1, -0.90]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 100, ki: 200, kd: 0}
  - name: B
    plant:
      numerator: [0.00250]        # static gain 0.025 rad per command unit
      denominator: [1, -0.90]
      offset: 0.0
      x0: 0.0
    variation: {wear: 0.001, pole_amplitude: 0.01, pole_period: 50, drift: 1.0e-5}
    noise: {process_std: 2.0e-6, measurement_std: 5.0e-6, encoder_step: 1.0e-6}
    model: {na: 1, nb: 1}
    pid: {kp: 100, ki: 200, kd: 0}
