# akf-ilcd: the paper's two axes on the in-process simulated drives (no CAN hardware, no root).
#   akf-ilcd config/default.yaml          (or: akf-ilcd --check-config config/default.yaml)
# Every key is described in docs/configuration.md; an unknown key is an error.
machine_id: gantry-sim             # names this machine in logs and status (A-Z a-z 0-9 _ - .)
state_dir: out/state               # learned state; relative to the current directory (git-ignored out/)

axes:                              # one entry per axis, in the order of the reference's columns
  - name: X                        # must be an axis of the scenario (simulated backend)
    node: 1                        # CANopen node id, 1..127, unique
    position_step: 1.0e-6          # metres per encoder count (0x6064)
    command_step: 1.0e-5           # drive-command units per count (0x2000)
    u_max: 1000                    # |u| clamp (drive-command units); saturations are counted
    following_error_max: 0.3       # m; |r - y| above this: quick stop, Fault
    max_step: 0.01                 # m; a larger change of y in one sample is rejected as impossible
    # x0 is left out: the simulated drive homes to the scenario's plant x0 (here 0.0)
    model:                         # the controller's nominal model (omit: the scenario's)
      numerator: [0.000691]        # Gx(z) = 0.000691 / (z - 0.9324)
      denominator: [1, -0.9324]
      na: 1                        # ARX orders, 1..3 (default: the transfer function's order)
      nb: 1
      offset: 0.0                  # sensor offset of the model [m]
  - name: Y
    node: 2
    position_step: 1.0e-6
    command_step: 1.0e-5
    u_max: 1000
    following_error_max: 0.3
    max_step: 0.01
    # x0: from the scenario (0.02); if given it must equal it
    model:
      numerator: [0.000980]        # Gy(z) = 0.000980 / (z - 0.9608)
      denominator: [1, -0.9608]
      na: 1
      nb: 1
      offset: 0.0

bus:
  backend: simulated               # simulated (in-process drives) or socketcan
  scenario: paper                  # plants of the drives: paper, repetitive or a scenario file
  # seed: 1                        # noise seed of the plants; default: the scenario's
  heartbeat_period: 0.1            # s, the simulated drives' heartbeat producer
  heartbeat_timeout: 0.25          # s without a heartbeat: the drive is lost (Fault)
  bring_up_timeout: 5.0            # s for every drive to reach Operation enabled
  faults:                          # fault injection into the simulated drives, all off
    drop_fraction: 0               # of the frames the drives send, [0, 1)
    delay_syncs: 0                 # TPDO1 this many SYNC periods late
    heartbeat_stop_after: 0        # s after start; 0: never
    silent_after: 0                # s after start the drives send nothing more; 0: never
    emcy: {trial: -1, sample: 100, node: 1, code: 0x7305}       # EMCY + Fault; trial -1: never
    glitch: {trial: -1, sample: 50, node: 1, value: 2147483647}  # one impossible position

trial:
  samples: 200                     # N; T = N * period = 2 s
  period: 0.01                     # Ts [s], 100 Hz; 1e-4..1
  reference: paper                 # the paper's profile (two axes) or a CSV file, relative to this file
  trials: 50                       # 0: run until stopped (--trials N overrides)
  max_bad_fraction: 0.05           # a trial with more rejected or missing samples is not learned
  learning_timeout: 1.0            # s at home waiting for the next input before counting it late
  autostart: true                  # false: bring the drives up and wait at home for a start command
  when_done: exit                  # after the trials: exit, or idle (wait at home for a start command)
  on_fault: exit                   # exit (status 3), or wait (drives disabled) for akf-ilc-ctl reset-fault
  on_persist_failure: continue     # the learned state cannot be written: continue (exit 4 at the end), or pause at home until it can

learning:
  q: 1000                          # Q = q I, tracking weight
  rho: 1.0e-3                      # R = rho I, input-change weight
  solver: riccati                  # riccati (O(N)) or dense (O(N^3))
  predictor: auto                  # hold, trend or auto (docs/experiment.md: "How auto decides")
  error_source: measured           # measured (e = r - y) or filtered (the state filter's y^)
  min_update_fraction: 0.25        # estimate used only if the filter updated on this fraction
  filter:                          # parameter AKF (spec 5a); the keys of scenario files
    alpha: 0.98                    # Qth forgetting factor, (0, 1)
    beta: 0.98                     # Reps forgetting factor, (0, 1)
    u_gate: 0                      # no update while |u(k)| <= u_gate
    reps0: 1.0e-10                 # initial Reps [m^2]
    reps_min: 1.0e-14              # Reps floor [m^2]
    qth_std_init: 3.0e-7           # per-sample parameter random-walk std, relative
    qth_std_min: 1.0e-7
    qth_std_max: 1.0e-6
    p0_std: 0.2                    # initial std of a, b (relative)
    p0_offset_std: 1.0e-3          # initial std of the offset [m]
    trial_std: 0.03                # P inflation at each trial start, a and b (relative)
    trial_offset_std: 1.0e-4       # ... and the offset [m]
  state_filter:                    # state filter y^ (spec 5b)
    alpha: 0.98
    beta: 0.98
    qx0: 4.0e-12                   # initial process noise variance [m^2]
    rx0: 25.0e-12                  # initial measurement noise variance [m^2]
    qx_min: 1.0e-13
    rx_min: 1.0e-12
    p0: 1.0e-10
  predictor_settings:              # the scenario files' predictor: section (spec 5c)
    acc_std: 3.0e-4                # trend: white-acceleration std per trial^2 (a, b relative)
    acc_offset_std: 1.0e-6         # ... offset [m]
    rate0_std: 0.01                # trend: initial rate std per trial
    rate0_offset_std: 1.0e-4
    forgetting: 0.9                # auto: weight of the past in the scores
    switch_on: 0.8                 # auto: a more extrapolating candidate below this fraction of the current one's score
    switch_off: 0.95               # auto: a less extrapolating one below 1/switch_off of it
    min_evidence: 3                # auto: scored trials before trend may be chosen
  divergence:                      # divergence guard (spec 7)
    enabled: true
    worse_than_idle: 1.5
    streak: 8
    significance: 100

realtime:
  priority: 80                     # SCHED_FIFO priority of the loop, 1..99 (where permitted)
  cpu: -1                          # CPU the loop thread is pinned to; -1: any
  lock_memory: true                # mlockall, so that no page fault stalls the loop

logging:
  level: info                      # trace, debug, info, warn, error

dds:                               # status and commands over DDS (akf-ilc-monitor, akf-ilc-ctl)
  enabled: true                    # false: no DDS at all (no status, no commands)
  domain_id: 0                     # 0..232; monitors and akf-ilc-ctl use the same
  config: dds/loopback.xml         # Cyclone XML, relative to this file; omit: Cyclone's defaults
  traces: true                     # publish each trial's r, y, u, e per axis (akfilc/trace)
  stats_period: 1.0                # s between loop-statistics samples
