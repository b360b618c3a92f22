#pragma once
// What akf-ilc-monitor shows, copied out of the DDS samples, and its text.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::monitor {

/// Seconds on the steady clock.
double steady_s();
/// A sample's string, "" for null.
std::string str(const char* s);
/// A sample's sequence, copied.
std::vector<double> values(const dds_sequence_double& seq);

struct StateView {
  akfilc_dds_Lifecycle state = akfilc_dds_INIT;
  std::int64_t trial = 0, planned = -1;
  bool paused = false;
  std::string fault;
  int fault_axis = -1;
  unsigned emcy = 0;
  double fault_value = 0.0;
  unsigned long long hash = 0;
  std::string version;
  // The learned state against the daemon's state file.
  bool unsaved = false, persist_hold = false;
  std::int64_t saved_next_trial = -1;
  unsigned long long persist_failures = 0;
  std::string persist_error;
};

struct AxisView {
  std::int64_t trial = 0;
  bool learned = true;
  double mae = 0, rms = 0, max_error = 0, contraction = 0, solve_ms = 0;
  std::vector<double> theta, theta_std;
  std::string predictor;
  unsigned long saturations = 0, rejected = 0;
  std::int64_t trial_end_ns = 0, received_ns = 0;
};

struct ReplyView {
  std::string request_id, reason;
  bool accepted = false;
  akfilc_dds_Lifecycle state = akfilc_dds_INIT;
};

struct MachineView {
  std::optional<StateView> state;
  bool alive = true;  // false: its state writer went (the daemon exited)
  std::map<std::string, AxisView> axes;
  std::optional<akfilc_dds_LoopStats> loop;  // plain data: no strings kept but the key
  std::optional<ReplyView> reply;
  double heard_s = 0.0;  // steady clock of the last sample
};

/// `v` with printf format `f`; "-" when it is not finite.
std::string fmt(const char* f, double v);
/// HH:MM:SS.mmm local time of a CLOCK_REALTIME stamp.
std::string clock_text(std::int64_t ns);
std::string fault_text(const StateView& s);
std::string planned_text(const StateView& s);
/// "" while the learned state is on disk, else what is unsaved and why (for an operator's eye).
std::string unsaved_text(const StateView& s);
std::string theta_text(const AxisView& a);
std::string window_text(const akfilc_dds_LoopWindow& w);
std::string service_text(const akfilc_dds_ServiceCounters& c);

}  // namespace akfilc::apps::monitor
