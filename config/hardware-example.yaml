# akf-ilcd on real CANopen CiA 402 drives on can0: an EXAMPLE to copy and edit, not to run as is.
# Every value that reads "MEASURE ..." is this machine's own: akf-ilcd refuses the file until each
# is replaced by the measured value (--check-config lists them all with their lines and what to
# measure). docs/configuration.md has the full reference and the drive-side settings.
#   ip link set can0 up type can bitrate 1000000
#   akf-ilcd --check-config /etc/akf-ilc/akf-ilcd.yaml   (exit 0: valid; 2: names file:line: key)
machine_id: gantry-1               # unique per machine: it names logs and status topics
state_dir: /var/lib/akf-ilc        # learned state (absolute: systemd's working directory is /)

axes:
  - name: X
    node: MEASURE the X drive's node id, as set on the drive (1..127, unique on the bus)
    mode: csp                      # cyclic synchronous position: u is the target position 0x607A
    position_step: MEASURE metres per count of 0x6064 and 0x607A (screw pitch / counts per rev)
    u_max: MEASURE the set-point clamp in metres (|u|); the axis's travel from x0 at most
    following_error_max: MEASURE metres of following error before a quick stop (a few mm at first)
    max_step: 0.01                 # m per sample: above the reference's fastest step (6.3 mm on X)
    x0: MEASURE the homed position in metres; the reference must start there (the paper's 0.0)
    homing:                        # CiA 402 homing mode 6 before every trial (can-protocol.md)
      method: MEASURE the drive's homing method 0x6098 that ends at x0 (e.g. 19-30, a home switch)
      timeout: 30                  # s: the slowest homing, from the far end of the travel
    model:                         # identify the axis in csp (set-point steps at trial.period)
      # y(k+1) = a y(k) + b u(k), u the target position: numerator [b], denominator [1, -a];
      # stable (|a| < 1); a servo loop with integral action has b / (1 - a) close to 1.
      numerator: MEASURE the identified numerator [b] (a list)
      denominator: MEASURE the identified denominator [1, -a] (a list)
      na: 1                        # raise to 2 or 3 only if a first-order fit is poor
      nb: 1
      offset: 0.0                  # sensor offset [m], if known
  - name: Y
    node: MEASURE the Y drive's node id, as set on the drive (1..127, unique on the bus)
    mode: csp
    position_step: MEASURE metres per count of 0x6064 and 0x607A
    u_max: MEASURE the set-point clamp in metres (|u|)
    following_error_max: MEASURE metres of following error before a quick stop
    max_step: 0.01
    x0: MEASURE the homed position in metres (the paper reference's Y starts at 0.02)
    homing:                        # CiA 402 homing mode 6 before every trial (can-protocol.md)
      method: MEASURE the drive's homing method 0x6098 that ends at x0 (e.g. 19-30, a home switch)
      timeout: 30                  # s: the slowest homing, from the far end of the travel
    model:                         # as X's
      numerator: MEASURE the identified numerator [b] (a list)
      denominator: MEASURE the identified denominator [1, -a] (a list)
      na: 1
      nb: 1
      offset: 0.0

bus:
  backend: socketcan
  interface: can0                  # the SocketCAN interface the drives are on
  heartbeat_timeout: 0.3           # s; >= 3x the drives' producer heartbeat time (0x1017 = 100 ms)
  bring_up_timeout: 10.0           # s: NMT start to Operation enabled, incl. brake release

trial:
  samples: 200                     # N
  period: 0.01                     # Ts [s]: must be the period the model was identified at
  reference: paper                 # or a CSV file relative to this file (k = 0..N, one column per axis)
  trials: 0                        # with autostart: run until stopped (systemctl stop sends SIGTERM)
  max_bad_fraction: 0.02           # stricter on real drives: a noisy trial is not learned from
  learning_timeout: 1.0            # s at home waiting for the next input
  autostart: false                 # a service must not move the machine at boot: the drives are
                                   # enabled at home and wait for `akf-ilc-ctl start N`
  when_done: idle                  # after a start N, wait at home for the next command
  on_fault: wait                   # in Fault, drives disabled: wait for `akf-ilc-ctl reset-fault`
                                   # (or stop); exit: status 3 and systemd restarts the daemon
  on_persist_failure: continue     # state_dir full or read-only: counted, on DDS and STATUS=, exit 4;
                                   # pause: hold at home, retrying, until the state can be written

learning:
  q: 1000                          # tracking weight; lower q for gentler updates on a new machine
  rho: 1.0e-3                      # input-change weight; raise it to slow learning down
  solver: riccati
  predictor: auto                  # follows wear and drift when it is there, holds otherwise
  error_source: measured
  min_update_fraction: 0.25
  divergence:
    enabled: true                  # never turn this off on a real machine
    worse_than_idle: 1.5
    streak: 8
    significance: 100

realtime:
  priority: 80                     # SCHED_FIFO; keep below the CAN interrupt thread on PREEMPT_RT
  cpu: 1                           # pin the loop to an isolated CPU (isolcpus=1) where possible
  lock_memory: true                # required for bounded latency

logging:
  level: info                      # journald; debug logs every transition and limit event

dds:                               # status (akf-ilc-monitor) and commands (akf-ilc-ctl)
  enabled: true
  domain_id: 0                     # one domain per shop floor; machine_id tells gantries apart
  config: dds/loopback.xml         # monitors on this controller only; for the shop-floor network,
                                   # a copy naming the interface (and DDS Security: tools/make-dds-pki)
  traces: true
  stats_period: 1.0
