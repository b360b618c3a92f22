machine_id: gantry-1
bus:
  scenario: paper
  seed: 7
  heartbeat_period: 0.05
  heartbeat_timeout: 0.2
  faults:
    drop_fraction: 0.01
    delay_syncs: 1
    heartbeat_stop_after: 3
    silent_after: 4
    emcy: {trial: 1, sample: 50, node: 2, code: 0x2310}
    glitch: {trial: 0, sample: 10, node: 1, value: 2147483647}
