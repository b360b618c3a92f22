learning:
  q: 1000
  rho: 1.0e-3
  solver: dense
  predictor: trend
  error_source: filtered
  min_update_fraction: 0.5
  filter: {alpha: 0.98, beta: 0.98, u_gate: 0, qth_std_min: 1e-7, qth_std_max: 1e-6}
  state_filter: {alpha: 0.9, p0: 1e-10}
  predictor_settings: {acc_std: 3e-4, switch_on: 0.5, switch_off: 0.8, min_evidence: 3}
  divergence: {enabled: false, worse_than_idle: 1.5, streak: 8, significance: 100}
realtime: {priority: 80, cpu: -1, lock_memory: false}
logging: {level: debug}
state_dir: out/state
