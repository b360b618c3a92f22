# akf-ilc-drive-sim: simulated CANopen CiA 402 axis drives emulating the paper's plant.
interface: vcan0
scenario: scenarios/paper.yaml   # plant, noise and variation of each axis (relative to this file)
# seed: 1                        # default: the scenario's
heartbeat_period: 0.1            # s, heartbeat producer (0x700 + node)
first_trial: 0                   # trial index of the first homing
axes:
  - name: X                      # an axis of the scenario
    node: 1                      # CANopen node id
    position_step: 1.0e-6        # metres per encoder count (0x6064)
    command_step: 1.0e-5         # drive-command units per count (0x2000)
  - name: Y
    node: 2
    position_step: 1.0e-6
    command_step: 1.0e-5
faults:                          # fault injection, all off by default
  drop_fraction: 0               # of the frames the drives send
  delay_syncs: 0                 # TPDO1 this many SYNC periods late
  heartbeat_stop_after: 0        # s; 0: never
  silent_after: 0                # s: send nothing more; 0: never
  emcy: {trial: -1, sample: 100, node: 1, code: 0x7305}
  glitch: {trial: -1, sample: 50, node: 1, value: 2147483647}
