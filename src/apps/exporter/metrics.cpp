// Fleet::Collect: the metric families of docs/operations.md ("Prometheus"), built from the
// fleet's picture at each scrape. Names follow Prometheus' conventions: base units (seconds,
// metres), _total for counters; labels machine_id, axis, and where a value has several kinds
// (state, window, outcome, index) one label for the kind.

#include <cstdio>

#include "fleet.hpp"

namespace akfilc::apps::exporter {

namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;
using Labels = std::vector<ClientMetric::Label>;

/// The families in the order first put, each with its metrics.
class Out {
 public:
  void gauge(const char* name, const char* help, Labels labels, double v) {
    put(name, help, MetricType::Gauge, std::move(labels)).gauge.value = v;
  }
  void counter(const char* name, const char* help, Labels labels, double v) {
    put(name, help, MetricType::Counter, std::move(labels)).counter.value = v;
  }
  std::vector<MetricFamily> take() { return std::move(families_); }

 private:
  ClientMetric& put(const char* name, const char* help, MetricType type, Labels labels) {
    auto [it, added] = at_.try_emplace(name, families_.size());
    if (added) families_.push_back(MetricFamily{name, help, type, {}});
    MetricFamily& f = families_[it->second];
    f.metric.emplace_back();
    f.metric.back().label = std::move(labels);
    return f.metric.back();
  }
  std::map<std::string, std::size_t> at_;
  std::vector<MetricFamily> families_;
};

constexpr akfilc_dds_Lifecycle kStates[] = {
    akfilc_dds_INIT,    akfilc_dds_CONNECTING, akfilc_dds_IDLE,     akfilc_dds_HOMING,
    akfilc_dds_RUNNING, akfilc_dds_LEARNING,   akfilc_dds_FINISHED, akfilc_dds_FAULT,
    akfilc_dds_STOPPED, akfilc_dds_PAUSED};

void put_state(Out& o, const Labels& id, const MachineMetrics& m) {
  const akfilc_dds_ControllerState& s = *m.state;
  // One series per state, 1 for the current one: alerts match a state by name.
  for (const auto st : kStates) {
    Labels l = id;
    l.push_back({"state", dds::to_string(st)});
    o.gauge("akfilc_state", "1 for the machine's lifecycle state, 0 for the others", l,
            s.state == st ? 1 : 0);
  }
  o.gauge("akfilc_trial", "The trial running, or the next one to run", id,
          static_cast<double>(s.trial));
  o.gauge("akfilc_trials_planned", "The run ends before this trial; -1: until stopped", id,
          static_cast<double>(s.trials_planned));
  o.gauge("akfilc_paused", "1 when a pause is requested or in effect", id, s.paused ? 1 : 0);
  o.gauge("akfilc_fault", "1 when the machine reports a fault", id, m.fault.empty() ? 0 : 1);
  if (!m.fault.empty()) {
    Labels l = id;
    l.push_back({"reason", valid_utf8(m.fault.c_str())});
    l.push_back({"fault_axis", std::to_string(s.fault_axis)});
    l.push_back({"emcy_code", std::to_string(s.emcy_code)});
    o.gauge("akfilc_fault_value", "The fault's value (e.g. the following error [m]), by reason", l,
            s.fault_value);
  }
  o.gauge("akfilc_learning_unsaved",
          "1 when what was learned is newer than the state file (a restart would lose it)", id,
          s.learning_unsaved ? 1 : 0);
  o.gauge("akfilc_persist_hold",
          "1 while trial.on_persist_failure: pause holds the machine at home until the state is "
          "written",
          id, s.persist_hold ? 1 : 0);
  o.gauge("akfilc_saved_next_trial", "The trial the state file on disk resumes at; -1: none", id,
          static_cast<double>(s.saved_next_trial));
  char hash[24];
  std::snprintf(hash, sizeof hash, "0x%016llx", static_cast<unsigned long long>(s.config_hash));
  Labels info = id;
  info.push_back({"version", valid_utf8(m.version.c_str())});
  info.push_back({"config_hash", hash});
  o.gauge("akfilc_info", "1, labelled with akf-ilcd's version and learning hash", info, 1);
}

void put_window(Out& o, const Labels& id, const char* window, const akfilc_dds_LoopWindow& w) {
  Labels l = id;
  l.push_back({"window", window});
  o.gauge("akfilc_loop_wakeup_p50_seconds", "Loop wake-up lateness, median", l,
          w.wakeup_p50_us * 1e-6);
  o.gauge("akfilc_loop_wakeup_p99_seconds", "Loop wake-up lateness, 99th percentile", l,
          w.wakeup_p99_us * 1e-6);
  o.gauge("akfilc_loop_wakeup_max_seconds", "Loop wake-up lateness, maximum", l,
          w.wakeup_max_us * 1e-6);
  o.gauge("akfilc_loop_exec_avg_seconds", "Loop work per tick, mean", l, w.exec_avg_us * 1e-6);
  o.gauge("akfilc_loop_exec_max_seconds", "Loop work per tick, maximum", l, w.exec_max_us * 1e-6);
}

void put_loop(Out& o, const Labels& id, const akfilc_dds_LoopStats& s) {
  put_window(o, id, "since_start", s.since_start);
  put_window(o, id, "last_trial", s.last_trial);
  const akfilc_dds_LoopWindow& w = s.since_start;
  const auto c = [&](const char* name, const char* help, Labels l, std::uint64_t v) {
    o.counter(name, help, std::move(l), static_cast<double>(v));
  };
  c("akfilc_loop_cycles_total", "Loop ticks since the daemon started", id, w.cycles);
  c("akfilc_loop_overruns_total", "Ticks whose work overran the period", id, w.overruns);
  c("akfilc_loop_missing_feedback_total", "Samples without a drive's feedback", id,
    w.missing_feedback);
  c("akfilc_loop_rejected_samples_total", "Samples rejected as impossible", id, w.rejected_samples);
  c("akfilc_loop_saturations_total", "Commands clamped to u_max", id, w.saturations);
  const akfilc_dds_ServiceCounters& d = s.service;
  const std::pair<const char*, std::uint64_t> outcomes[] = {
      {"accepted", d.accepted},
      {"rejected_invalid", d.rejected_invalid},
      {"rejected_refused", d.rejected_refused},
      {"rate_limited", d.rate_limited},
      {"duplicate", d.duplicates}};
  for (const auto& [outcome, v] : outcomes) {
    Labels l = id;
    l.push_back({"outcome", outcome});
    c("akfilc_dds_commands_total", "Commands for this machine, each answered once, by outcome", l,
      v);
  }
  c("akfilc_dds_commands_ignored_total", "Commands for other machine ids (not answered)", id,
    d.ignored);
  c("akfilc_dds_samples_written_total", "DDS samples the daemon wrote", id, d.samples_written);
  c("akfilc_dds_samples_dropped_total", "DDS samples dropped (the daemon's queue was full)", id,
    d.samples_dropped);
  c("akfilc_dds_write_errors_total", "DDS writes that failed", id, d.write_errors);
  c("akfilc_persist_failures_total", "Writes of the learned state that failed", id,
    s.persist_failures);
}

void put_vector(Out& o, const char* name, const char* help, const Labels& axis,
                const std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    Labels l = axis;
    l.push_back({"index", std::to_string(i)});
    o.gauge(name, help, l, v[i]);
  }
}

void put_axis(Out& o, const Labels& axis, const AxisMetrics& a) {
  o.gauge("akfilc_axis_trial", "The trial of the axis' last status", axis,
          static_cast<double>(a.trial));
  o.gauge("akfilc_axis_learned", "1 when the last trial was learned from", axis, a.learned ? 1 : 0);
  o.gauge("akfilc_axis_mae_meters", "Mean |r - y| of the last trial", axis, a.mae);
  o.gauge("akfilc_axis_rms_meters", "RMS of r - y of the last trial", axis, a.rms);
  o.gauge("akfilc_axis_max_error_meters", "Max |r - y| of the last trial", axis, a.max_error);
  o.gauge("akfilc_axis_contraction", "||I - G^ L||_2 of the law for the next trial", axis,
          a.contraction);
  o.gauge("akfilc_axis_solve_seconds", "ILC update time of the last trial", axis,
          a.solve_ms * 1e-3);
  o.gauge("akfilc_axis_saturations", "Commands clamped in the last trial", axis,
          static_cast<double>(a.saturations));
  o.gauge("akfilc_axis_rejected_samples", "Missing or rejected samples in the last trial", axis,
          static_cast<double>(a.rejected));
  put_vector(o, "akfilc_axis_theta", "The parameter filter's estimate [a.., b.., offset]", axis,
             a.theta);
  put_vector(o, "akfilc_axis_theta_std", "Its standard deviations", axis, a.theta_std);
  Labels p = axis;
  p.push_back({"predictor", a.predictor});
  o.gauge("akfilc_axis_predictor_info", "1, labelled with the predictor of the next trial", p, 1);
  const auto c = [&](const char* name, const char* help, std::uint64_t v) {
    o.counter(name, help, axis, static_cast<double>(v));
  };
  c("akfilc_trial_statuses_total", "Trial statuses received by this exporter (new trials)",
    a.statuses);
  c("akfilc_trial_status_repeats_total", "The same trial's status received again", a.repeats);
  c("akfilc_trial_status_gaps_total", "Trials whose status this exporter never received", a.gaps);
  c("akfilc_trials_learned_total", "Received trial statuses that were learned from",
    a.learned_total);
}

}  // namespace

std::vector<MetricFamily> Fleet::Collect() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Out o;
  for (const auto& [machine_id, m] : machines_) {
    const Labels id{{"machine_id", machine_id}};
    o.gauge("akfilc_up", "1 while the daemon's state writer is alive; 0 once it stopped or died",
            id, m.up ? 1 : 0);
    o.counter("akfilc_down_total", "Times the daemon's state writer went", id,
              static_cast<double>(m.downs));
    o.gauge("akfilc_last_sample_timestamp_seconds", "The newest sample's stamp (Unix time)", id,
            static_cast<double>(m.last_stamp_ns) * 1e-9);
    if (m.state) put_state(o, id, m);
    if (m.loop) put_loop(o, id, *m.loop);
    for (const auto& [axis, a] : m.axes) {
      Labels l = id;
      l.push_back({"axis", axis});
      put_axis(o, l, a);
    }
  }
  o.gauge("akfilc_exporter_machines", "Machines this exporter has seen", {},
          static_cast<double>(machines_.size()));
  const char* topics[] = {"akfilc/state", "akfilc/trial_status", "akfilc/loop_stats"};
  for (int i = 0; i < 3; ++i) {
    o.counter("akfilc_exporter_samples_total", "DDS samples this exporter took, by topic",
              {{"topic", topics[i]}}, static_cast<double>(received_[i]));
  }
  o.counter("akfilc_exporter_dropped_samples_total",
            "Samples of machines or axes beyond the exporter's bounds (4096, 64 a machine)", {},
            static_cast<double>(dropped_));
  return o.take();
}

}  // namespace akfilc::apps::exporter
