# Prometheus alert rules for akf-ilc-exporter's metrics (docs/operations.md, "Prometheus").
# Checked by `promtool check rules`; tests/fleet/akf-ilc.rules.test.yml makes each one fire and
# clear (`promtool test rules`). Windows and bounds are the shipped defaults: a site whose trials
# take longer than a few minutes, or whose loop period is not 1..10 ms, copies this file and
# changes them (the comments say what each depends on).
groups:
  - name: akf-ilc
    rules:
      # The last state a machine reported is Fault (drives disabled; akf-ilc-ctl reset-fault or
      # a restart by systemd with trial.on_fault: exit). Kept while the daemon is down too: the
      # last thing known of it is the fault.
      - alert: AkfIlcFault
        expr: akfilc_state{state="Fault"} == 1
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.machine_id }} is in Fault"

      # Running or learning, but no trial learned from for 10 minutes: stuck in a trial, or every
      # trial refused as "not learned" (too many bad samples). 10 minutes is many trials of the
      # shipped 2 s ones; longer trials need a longer window.
      - alert: AkfIlcLearningStalled
        expr: |
          max by (machine_id) (akfilc_state{state=~"Running|Learning"}) == 1
          unless on (machine_id)
          sum by (machine_id) (increase(akfilc_trials_learned_total[10m])) > 0
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.machine_id }} has learned from no trial for 15 minutes"

      # The loop woke up late by more than 0.5 ms at the 99th percentile in the last trial, for
      # two minutes: half of a 1 ms period, a twentieth of the shipped 10 ms. Bound it by the
      # site's period (trial.period).
      - alert: AkfIlcLoopLatencyHigh
        expr: akfilc_loop_wakeup_p99_seconds{window="last_trial"} > 0.0005
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.machine_id }}: loop wake-up p99 {{ $value }} s"

      # A write of the learned state failed in the last 15 minutes: a restart would resume from
      # an older state (the daemon's log says why: disk full, permissions, state_dir). The second
      # half covers a count first seen above 0 (failures between a daemon's start and the first
      # scrape, which increase() cannot see): it holds until the series is 15 minutes old.
      - alert: AkfIlcPersistenceFailing
        expr: |
          increase(akfilc_persist_failures_total[15m]) > 0
          or (akfilc_persist_failures_total > 0 unless akfilc_persist_failures_total offset 15m)
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.machine_id }} cannot persist its learned state"

      # What the machine learned is newer than its state file (state_dir full or read-only): a
      # restart would lose it. Holds as long as that is so, also while trial.on_persist_failure:
      # pause holds the machine at home (its retries are not counted as failures), and after the
      # daemon exited with status 4 (its last state stays on the domain) until it runs again.
      - alert: AkfIlcLearningUnsaved
        expr: akfilc_learning_unsaved == 1
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.machine_id }}: the learned state is not saved, a restart loses it"

      # The daemon's DDS writer left (stopped) or its lease ran out (crashed, host or network
      # gone) a minute ago, and it had not finished its run.
      - alert: AkfIlcDown
        expr: |
          akfilc_up == 0
          unless on (machine_id) akfilc_state{state="Finished"} == 1
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.machine_id }} is gone from the DDS domain"
