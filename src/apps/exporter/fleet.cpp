#include "fleet.hpp"

namespace akfilc::apps::exporter {

namespace {

std::string str(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

std::vector<double> values(const dds_sequence_double& seq) {
  if (seq._buffer == nullptr) return {};
  return std::vector<double>(seq._buffer, seq._buffer + seq._length);
}

/// The length of the valid UTF-8 sequence at `p` (RFC 3629: no overlongs, no surrogates, at most
/// U+10FFFF), 0 if there is none.
std::size_t utf8_length(const unsigned char* p, std::size_t left) {
  const unsigned c = p[0];
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (left < n || p[1] < lo || p[1] > hi) return 0;
  for (std::size_t i = 2; i < n; ++i) {
    if (p[i] < 0x80 || p[i] > 0xBF) return 0;
  }
  return n;
}

}  // namespace

std::string valid_utf8(const char* s) {
  std::string out;
  if (s == nullptr) return out;
  const auto* p = reinterpret_cast<const unsigned char*>(s);
  std::size_t left = std::char_traits<char>::length(s);
  while (left > 0) {
    const std::size_t n = utf8_length(p, left);
    if (n == 0) {
      out += "\xEF\xBF\xBD";
      ++p;
      --left;
      continue;
    }
    out.append(reinterpret_cast<const char*>(p), n);
    p += n;
    left -= n;
  }
  return out;
}

MachineMetrics* Fleet::machine(const char* machine_id) {
  if (machine_id == nullptr || (!only_.empty() && only_ != machine_id)) return nullptr;
  std::string id = valid_utf8(machine_id);
  const auto it = machines_.find(id);
  if (it != machines_.end()) return &it->second;
  if (machines_.size() >= kMaxMachines) {
    ++dropped_;
    return nullptr;
  }
  return &machines_[std::move(id)];
}

void Fleet::on_state(const akfilc_dds_ControllerState& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++received_[0];
  MachineMetrics* const m = machine(s.machine_id);
  if (m == nullptr) return;
  m->state = s;
  // The strings are the loan's, not ours.
  m->state->machine_id = m->state->fault = m->state->version = m->state->persist_error = nullptr;
  m->fault = str(s.fault);
  m->version = str(s.version);
  m->up = true;
  m->last_stamp_ns = std::max(m->last_stamp_ns, s.stamp_ns);
}

void Fleet::on_state_gone(const char* machine_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  MachineMetrics* const m = machine(machine_id);
  if (m == nullptr || !m->up) return;
  m->up = false;
  ++m->downs;
}

void Fleet::on_status(const akfilc_dds_TrialStatus& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++received_[1];
  MachineMetrics* const m = machine(s.machine_id);
  if (m == nullptr) return;
  std::string axis = valid_utf8(s.axis);
  if (m->axes.size() >= kMaxAxesPerMachine && m->axes.count(axis) == 0) {
    ++dropped_;
    return;
  }
  AxisMetrics& a = m->axes[std::move(axis)];
  // The count: a trial not seen just before is new; the same one again is a repeat. A trial
  // number that goes back is a new run (reset of learning); one that jumps ahead skipped some.
  if (a.statuses > 0 && s.trial == a.trial) {
    ++a.repeats;
  } else {
    if (a.statuses > 0 && s.trial > a.trial + 1)
      a.gaps += static_cast<std::uint64_t>(s.trial - a.trial - 1);
    ++a.statuses;
    if (s.learned) ++a.learned_total;
  }
  a.trial = s.trial;
  a.learned = s.learned;
  a.mae = s.mae;
  a.rms = s.rms;
  a.max_error = s.max_error;
  a.contraction = s.contraction;
  a.solve_ms = s.solve_ms;
  a.theta = values(s.theta);
  a.theta_std = values(s.theta_std);
  a.predictor = valid_utf8(s.predictor);
  a.saturations = s.saturations;
  a.rejected = s.rejected_samples;
  m->last_stamp_ns = std::max(m->last_stamp_ns, s.stamp_ns);
}

void Fleet::on_loop(const akfilc_dds_LoopStats& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++received_[2];
  MachineMetrics* const m = machine(s.machine_id);
  if (m == nullptr) return;
  m->loop = s;
  m->loop->machine_id = nullptr;
  m->last_stamp_ns = std::max(m->last_stamp_ns, s.stamp_ns);
}

std::size_t Fleet::machines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return machines_.size();
}

}  // namespace akfilc::apps::exporter
