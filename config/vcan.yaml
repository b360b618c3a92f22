# akf-ilcd over a virtual CAN bus against the separate simulated-drive process:
#   akf-ilc-drive-sim config/drive-sim.yaml &     (vcan0, nodes 1 and 2, the paper scenario)
#   akf-ilcd config/vcan.yaml
# Node ids and scales must equal config/drive-sim.yaml's (a test holds them in step); the models
# and homed positions are the paper scenario's, which the daemon cannot read over the bus.
# Every key is described in docs/configuration.md; an unknown key is an error.
machine_id: gantry-vcan            # names this machine in logs and status
state_dir: out/state-vcan          # learned state; relative to the current directory

axes:
  - name: X
    node: 1                        # = drive-sim.yaml axes[0].node
    mode: raw                      # the paper's plant takes the drive command 0x2000 (not csp)
    position_step: 1.0e-6          # m per count, = drive-sim.yaml
    command_step: 1.0e-5           # command units per count, = drive-sim.yaml
    u_max: 1000                    # |u| clamp (command units)
    following_error_max: 0.3       # m: quick stop, Fault
    max_step: 0.01                 # m per sample: a larger change is rejected
    x0: 0.0                        # homed position [m] (the scenario plant's x0)
    eds: eds/akf-ilc-drive-sim.eds # --check-config: every object akf-ilcd writes is in it
    identity: {vendor_id: 0x00000A1F, product_code: 0x00000402}  # checked against 0x1018
    model:                         # the controller's nominal model
      numerator: [0.000691]        # Gx(z) = 0.000691 / (z - 0.9324)
      denominator: [1, -0.9324]
      na: 1
      nb: 1
      offset: 0.0
  - name: Y
    node: 2
    mode: raw
    position_step: 1.0e-6
    command_step: 1.0e-5
    u_max: 1000
    following_error_max: 0.3
    max_step: 0.01
    x0: 0.02
    eds: eds/akf-ilc-drive-sim.eds
    identity: {vendor_id: 0x00000A1F, product_code: 0x00000402}
    model:
      numerator: [0.000980]        # Gy(z) = 0.000980 / (z - 0.9608)
      denominator: [1, -0.9608]
      na: 1
      nb: 1
      offset: 0.0

bus:
  backend: socketcan
  interface: vcan0                 # = drive-sim.yaml interface
  heartbeat_timeout: 0.25          # s; drive-sim sends one every 0.1 s
  bring_up_timeout: 5.0            # s to commission the drives by SDO and reach Operation enabled
  heartbeat_period: 0.1            # s, written to each drive's 0x1017

trial:
  samples: 200                     # N
  period: 0.01                     # Ts [s], 100 Hz
  reference: paper                 # the paper's two-axis profile
  trials: 50                       # 0: until stopped
  max_bad_fraction: 0.05           # more bad samples: the trial is not learned from
  learning_timeout: 1.0            # s waiting at home for the next input
  when_done: exit                  # idle: wait at home for `akf-ilc-ctl start N`

learning:                          # the defaults of docs/configuration.md (as config/default.yaml)
  q: 1000
  rho: 1.0e-3
  solver: riccati
  predictor: auto
  error_source: measured
  min_update_fraction: 0.25

realtime:
  priority: 80                     # SCHED_FIFO where permitted
  cpu: -1                          # any CPU
  lock_memory: true

logging:
  level: info

dds:                               # status and commands on loopback (akf-ilc-monitor, akf-ilc-ctl)
  enabled: true
  domain_id: 0
  config: dds/loopback.xml
  traces: true
  stats_period: 1.0
