#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <akfilc/dds/domain.hpp>
#include <akfilc/dds/json.hpp>

namespace akfilc::dds {

namespace {

// Insertion order, so that a line reads in the IDL's order.
using Json = nlohmann::ordered_json;

std::string str(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

// nlohmann writes a non-finite double as null already; saying so here keeps that visible.
Json num(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

template <typename Seq>
Json array(const Seq& seq) {
  Json a = Json::array();
  for (std::uint32_t i = 0; i < seq._length; ++i) a.push_back(num(seq._buffer[i]));
  return a;
}

Json head(const char* topic, std::int64_t received_ns) {
  Json j;
  j["topic"] = topic;
  j["received_ns"] = received_ns;
  return j;
}

std::string line(const Json& j) {
  // Replace invalid UTF-8 (a remote writer's string is not ours to trust) instead of throwing.
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json window(const akfilc_dds_LoopWindow& w) {
  Json j;
  j["wakeup_p50_us"] = num(w.wakeup_p50_us);
  j["wakeup_p99_us"] = num(w.wakeup_p99_us);
  j["wakeup_max_us"] = num(w.wakeup_max_us);
  j["exec_avg_us"] = num(w.exec_avg_us);
  j["exec_max_us"] = num(w.exec_max_us);
  j["cycles"] = w.cycles;
  j["overruns"] = w.overruns;
  j["missing_feedback"] = w.missing_feedback;
  j["rejected_samples"] = w.rejected_samples;
  j["saturations"] = w.saturations;
  return j;
}

Json service(const akfilc_dds_ServiceCounters& c) {
  Json j;
  j["commands"] = c.commands;
  j["accepted"] = c.accepted;
  j["rejected_invalid"] = c.rejected_invalid;
  j["rejected_refused"] = c.rejected_refused;
  j["rate_limited"] = c.rate_limited;
  j["duplicates"] = c.duplicates;
  j["ignored"] = c.ignored;
  j["samples_written"] = c.samples_written;
  j["samples_dropped"] = c.samples_dropped;
  j["write_errors"] = c.write_errors;
  return j;
}

}  // namespace

std::string to_json(const akfilc_dds_ControllerState& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::state), received_ns);
  j["machine_id"] = str(s.machine_id);
  j["state"] = to_string(s.state);
  j["trial"] = s.trial;
  j["trials_planned"] = s.trials_planned;
  j["paused"] = s.paused;
  j["fault"] = str(s.fault);
  j["fault_axis"] = s.fault_axis;
  j["emcy_code"] = s.emcy_code;
  j["fault_value"] = num(s.fault_value);
  char hash[24];
  std::snprintf(hash, sizeof hash, "0x%016llx", static_cast<unsigned long long>(s.config_hash));
  j["config_hash"] = hash;
  j["version"] = str(s.version);
  j["stamp_ns"] = s.stamp_ns;
  return line(j);
}

std::string to_json(const akfilc_dds_TrialStatus& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::trial_status), received_ns);
  j["machine_id"] = str(s.machine_id);
  j["axis"] = str(s.axis);
  j["trial"] = s.trial;
  j["learned"] = s.learned;
  j["mae"] = num(s.mae);
  j["rms"] = num(s.rms);
  j["max_error"] = num(s.max_error);
  j["theta"] = array(s.theta);
  j["theta_std"] = array(s.theta_std);
  j["predictor"] = str(s.predictor);
  j["contraction"] = num(s.contraction);
  j["solve_ms"] = num(s.solve_ms);
  j["saturations"] = s.saturations;
  j["rejected_samples"] = s.rejected_samples;
  j["trial_end_ns"] = s.trial_end_ns;
  j["stamp_ns"] = s.stamp_ns;
  return line(j);
}

std::string to_json(const akfilc_dds_LoopStats& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::loop_stats), received_ns);
  j["machine_id"] = str(s.machine_id);
  j["trial"] = s.trial;
  j["since_start"] = window(s.since_start);
  j["last_trial"] = window(s.last_trial);
  j["stamp_ns"] = s.stamp_ns;
  j["service"] = service(s.service);
  return line(j);
}

std::string to_json(const akfilc_dds_CommandReply& s, std::int64_t received_ns) {
  Json j = head(topic_name(TopicKind::command_reply), received_ns);
  j["machine_id"] = str(s.machine_id);
  j["request_id"] = str(s.request_id);
  j["accepted"] = s.accepted;
  j["reason"] = str(s.reason);
  j["state"] = to_string(s.state);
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
