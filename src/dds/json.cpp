#include <cmath>
#include <concepts>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <akfilc/dds/domain.hpp>
#include <akfilc/dds/json.hpp>

namespace akfilc::dds {

namespace {

// Insertion order, so that a line reads in the IDL's order.
using Json = nlohmann::ordered_json;

// What a field of an IDL sample becomes: a string (null: empty), a number, a boolean, an array.
Json value(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

// nlohmann writes a non-finite double as null already; saying so here keeps that visible.
Json value(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

template <std::integral T>
Json value(T v) {
  return v;
}

// A Cyclone sequence (dds_sequence_double and the like).
template <typename T>
concept Sequence = requires(const T& seq) {
  seq._buffer + seq._length;
};

template <Sequence Seq>
Json value(const Seq& seq) {
  Json a = Json::array();
  for (std::uint32_t i = 0; i < seq._length; ++i) a.push_back(value(seq._buffer[i]));
  return a;
}

void put(Json&) {}

// `key, field, key, field, ...` into j, in that order (the IDL's).
template <typename Field, typename... Rest>
void put(Json& j, const char* key, const Field& field, const Rest&... rest) {
  j[key] = value(field);
  put(j, rest...);
}

Json head(const char* topic, std::int64_t received_ns) {
  Json j;
  put(j, "topic", topic, "received_ns", received_ns);
  return j;
}

std::string line(const Json& j) {
  // Replace invalid UTF-8 (a remote writer's string is not ours to trust) instead of throwing.
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json window(const akfilc_dds_LoopWindow& w) {
  Json j;
  put(j, "wakeup_p50_us", w.wakeup_p50_us, "wakeup_p99_us", w.wakeup_p99_us, "wakeup_max_us",
      w.wakeup_max_us, "exec_avg_us", w.exec_avg_us, "exec_max_us", w.exec_max_us, "cycles",
      w.cycles, "overruns", w.overruns, "missing_feedback", w.missing_feedback, "rejected_samples",
      w.rejected_samples, "saturations", w.saturations);
  return j;
}

Json service(const akfilc_dds_ServiceCounters& c) {
  Json j;
  put(j, "commands", c.commands, "accepted", c.accepted, "rejected_invalid", c.rejected_invalid,
      "rejected_refused", c.rejected_refused, "rate_limited", c.rate_limited, "duplicates",
      c.duplicates, "ignored", c.ignored, "samples_written", c.samples_written, "samples_dropped",
      c.samples_dropped, "write_errors", c.write_errors);
  return j;
}

}  // namespace

std::string to_json(const akfilc_dds_ControllerState& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::state), received_ns);
  char hash[24];
  std::snprintf(hash, sizeof hash, "0x%016llx", static_cast<unsigned long long>(s.config_hash));
  put(j, "machine_id", s.machine_id, "state", to_string(s.state), "trial", s.trial,
      "trials_planned", s.trials_planned, "paused", s.paused, "fault", s.fault, "fault_axis",
      s.fault_axis, "emcy_code", s.emcy_code, "fault_value", s.fault_value, "config_hash", hash,
      "version", s.version, "stamp_ns", s.stamp_ns, "persist_failures", s.persist_failures,
      "learning_unsaved", s.learning_unsaved, "saved_next_trial", s.saved_next_trial,
      "persist_hold", s.persist_hold, "persist_error", s.persist_error);
  return line(j);
}

std::string to_json(const akfilc_dds_TrialStatus& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::trial_status), received_ns);
  put(j, "machine_id", s.machine_id, "axis", s.axis, "trial", s.trial, "learned", s.learned, "mae",
      s.mae, "rms", s.rms, "max_error", s.max_error, "theta", s.theta, "theta_std", s.theta_std,
      "predictor", s.predictor, "contraction", s.contraction, "solve_ms", s.solve_ms, "saturations",
      s.saturations, "rejected_samples", s.rejected_samples, "trial_end_ns", s.trial_end_ns,
      "stamp_ns", s.stamp_ns, "wt_gain", s.wt_gain, "wt_active", s.wt_active, "wt_cut", s.wt_cut,
      "wt_backoffs", s.wt_backoffs, "wt_disabled", s.wt_disabled, "state_saved", s.state_saved,
      "persist_error", s.persist_error, "predictor_scores", s.predictor_scores);
  return line(j);
}

std::string to_json(const akfilc_dds_LoopStats& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::loop_stats), received_ns);
  put(j, "machine_id", s.machine_id, "trial", s.trial);
  j["since_start"] = window(s.since_start);
  j["last_trial"] = window(s.last_trial);
  put(j, "stamp_ns", s.stamp_ns);
  j["service"] = service(s.service);
  j["persist_failures"] = s.persist_failures;
  return line(j);
}

std::string to_json(const akfilc_dds_CommandReply& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::command_reply), received_ns);
  put(j, "machine_id", s.machine_id, "request_id", s.request_id, "accepted", s.accepted, "reason",
      s.reason, "state", to_string(s.state));
  return line(j);
}

std::string instance_gone_json(const char* topic, const std::string& machine_id,
                               const std::string& axis, bool disposed, std::int64_t received_ns) {
  Json j = head(topic, received_ns);
  j["machine_id"] = machine_id;
  if (!axis.empty()) j["axis"] = axis;
  j["instance_state"] = disposed ? "disposed" : "no_writers";
  return line(j);
}

}  // namespace akfilc::dds
