# promtool test rules for share/prometheus/akf-ilc.rules.yml (ctest fleet.rules): each alert fires
# on the series that should raise it, stays quiet on its look-alikes, and clears.
rule_files:
  - ../../share/prometheus/akf-ilc.rules.yml
evaluation_interval: 1m

tests:
  - name: fault fires while the state is Fault, and clears on reset-fault
    interval: 1m
    input_series:
      - series: 'akfilc_state{machine_id="m1",state="Fault"}'
        values: '0 0 1 1 1 0 0'
      - series: 'akfilc_state{machine_id="m2",state="Fault"}'
        values: '0x6'
    alert_rule_test:
      - {eval_time: 1m, alertname: AkfIlcFault, exp_alerts: []}
      - eval_time: 3m
        alertname: AkfIlcFault
        exp_alerts:
          - exp_labels: {machine_id: m1, state: Fault, severity: critical}
            exp_annotations: {summary: "m1 is in Fault"}
      - {eval_time: 6m, alertname: AkfIlcFault, exp_alerts: []}

  - name: learning stalls when running without a learned trial, and clears when learning resumes
    interval: 1m
    input_series:
      # m1 learns for 10 minutes, then its trials stop counting as learned, then resume at 31m.
      - series: 'akfilc_state{machine_id="m1",state="Running"}'
        values: '1x40'
      - series: 'akfilc_trials_learned_total{machine_id="m1",axis="X"}'
        values: '0+1x10 10x20 11+1x9'
      # m2 learns throughout; m3 is idle (not running) with nothing learned: neither fires.
      - series: 'akfilc_state{machine_id="m2",state="Learning"}'
        values: '1x40'
      - series: 'akfilc_trials_learned_total{machine_id="m2",axis="X"}'
        values: '0+1x40'
      - series: 'akfilc_state{machine_id="m3",state="Running"}'
        values: '0x40'
      - series: 'akfilc_trials_learned_total{machine_id="m3",axis="X"}'
        values: '5x40'
    alert_rule_test:
      - {eval_time: 15m, alertname: AkfIlcLearningStalled, exp_alerts: []}
      - eval_time: 27m
        alertname: AkfIlcLearningStalled
        exp_alerts:
          - exp_labels: {machine_id: m1, severity: warning}
            exp_annotations: {summary: "m1 has learned from no trial for 15 minutes"}
      - {eval_time: 33m, alertname: AkfIlcLearningStalled, exp_alerts: []}

  - name: a stuck machine (running, no trial status at all) counts as stalled
    interval: 1m
    input_series:
      - series: 'akfilc_state{machine_id="m4",state="Running"}'
        values: '1x10'
    alert_rule_test:
      - {eval_time: 4m, alertname: AkfIlcLearningStalled, exp_alerts: []}
      - eval_time: 6m
        alertname: AkfIlcLearningStalled
        exp_alerts:
          - exp_labels: {machine_id: m4, severity: warning}
            exp_annotations: {summary: "m4 has learned from no trial for 15 minutes"}

  - name: loop latency fires after two minutes above the bound in the last trial, and clears
    interval: 1m
    input_series:
      - series: 'akfilc_loop_wakeup_p99_seconds{machine_id="m1",window="last_trial"}'
        values: '0.00005x4 0.002x5 0.00005x5'
      # since start keeps the old peak: not what the alert looks at
      - series: 'akfilc_loop_wakeup_p99_seconds{machine_id="m1",window="since_start"}'
        values: '0.00005x4 0.002x10'
    alert_rule_test:
      - {eval_time: 6m, alertname: AkfIlcLoopLatencyHigh, exp_alerts: []}
      - eval_time: 8m
        alertname: AkfIlcLoopLatencyHigh
        exp_alerts:
          - exp_labels: {machine_id: m1, window: last_trial, severity: warning}
            exp_annotations: {summary: "m1: loop wake-up p99 0.002 s"}
      - {eval_time: 12m, alertname: AkfIlcLoopLatencyHigh, exp_alerts: []}

  - name: persistence fires on a failed write, and clears 15 minutes after the last
    interval: 1m
    input_series:
      - series: 'akfilc_persist_failures_total{machine_id="m1"}'
        values: '0x3 1 2 2x25'
      - series: 'akfilc_persist_failures_total{machine_id="m2"}'
        values: '0x30'
    alert_rule_test:
      - {eval_time: 2m, alertname: AkfIlcPersistenceFailing, exp_alerts: []}
      - eval_time: 5m
        alertname: AkfIlcPersistenceFailing
        exp_alerts:
          - exp_labels: {machine_id: m1, severity: critical}
            exp_annotations: {summary: "m1 cannot persist its learned state"}
      - {eval_time: 25m, alertname: AkfIlcPersistenceFailing, exp_alerts: []}

  - name: persistence fires on a count first seen above 0, until the series is 15 minutes old
    interval: 1m
    input_series:
      - series: 'akfilc_persist_failures_total{machine_id="m3"}'
        values: '_x2 4x30'
    alert_rule_test:
      - eval_time: 3m
        alertname: AkfIlcPersistenceFailing
        exp_alerts:
          - exp_labels: {machine_id: m3, severity: critical}
            exp_annotations: {summary: "m3 cannot persist its learned state"}
      - {eval_time: 20m, alertname: AkfIlcPersistenceFailing, exp_alerts: []}

  - name: unsaved learning fires while the state file is behind, and clears once it is written
    interval: 1m
    input_series:
      - series: 'akfilc_learning_unsaved{machine_id="m1"}'
        values: '0 0 1 1 1 0 0'
      - series: 'akfilc_learning_unsaved{machine_id="m2"}'
        values: '0x6'
    alert_rule_test:
      - {eval_time: 1m, alertname: AkfIlcLearningUnsaved, exp_alerts: []}
      - eval_time: 3m
        alertname: AkfIlcLearningUnsaved
        exp_alerts:
          - exp_labels: {machine_id: m1, severity: critical}
            exp_annotations: {summary: "m1: the learned state is not saved, a restart loses it"}
      - {eval_time: 6m, alertname: AkfIlcLearningUnsaved, exp_alerts: []}

  - name: down fires a minute after the writer left, not for a finished run, and clears
    interval: 1m
    input_series:
      - series: 'akfilc_up{machine_id="m1"}'
        values: '1 1 0 0 0 0 1 1'
      - series: 'akfilc_state{machine_id="m1",state="Finished"}'
        values: '0x7'
      - series: 'akfilc_up{machine_id="m2"}'
        values: '1 1 0 0 0 0 0 0'
      - series: 'akfilc_state{machine_id="m2",state="Finished"}'
        values: '0 1 1 1 1 1 1 1'
    alert_rule_test:
      - {eval_time: 2m, alertname: AkfIlcDown, exp_alerts: []}
      - eval_time: 4m
        alertname: AkfIlcDown
        exp_alerts:
          - exp_labels: {machine_id: m1, severity: warning}
            exp_annotations: {summary: "m1 is gone from the DDS domain"}
      - {eval_time: 7m, alertname: AkfIlcDown, exp_alerts: []}
