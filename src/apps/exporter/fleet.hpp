#pragma once
// akf-ilc-exporter's picture of the floor: every machine's last ControllerState, TrialStatus per
// axis and LoopStats as they arrived over DDS, and the exporter's own count of the trial statuses
// it received (so that a lost or doubled trial shows). The DDS thread updates it, the HTTP
// server's threads read it at each scrape (collect, in metrics.cpp): one mutex between them.

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>
#include <string>
#include <vector>

#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::exporter {

struct AxisMetrics {
  std::int64_t trial = -1;
  bool learned = false;
  double mae = 0, rms = 0, max_error = 0, contraction = 0, solve_ms = 0;
  std::vector<double> theta, theta_std;
  std::string predictor;
  unsigned long saturations = 0, rejected = 0;
  // The exporter's own counts since it started.
  std::uint64_t statuses = 0;  ///< trial statuses of a trial not seen just before
  std::uint64_t repeats = 0;   ///< the same trial's status again (e.g. a durable copy)
  std::uint64_t gaps = 0;      ///< trial numbers skipped: statuses this exporter never got
  std::uint64_t learned_total = 0;
};

struct MachineMetrics {
  bool up = false;  ///< its state writer is alive (false: stopped, crashed or not yet seen)
  std::optional<akfilc_dds_ControllerState> state;  ///< strings copied below, pointers null
  std::string fault, version;
  std::map<std::string, AxisMetrics> axes;
  std::optional<akfilc_dds_LoopStats> loop;  ///< plain numbers, machine_id null
  std::int64_t last_stamp_ns = 0;            ///< the newest sample's stamp (CLOCK_REALTIME)
  std::uint64_t downs = 0;                   ///< times its state writer went
};

/// `s` with every invalid UTF-8 sequence replaced by U+FFFD: a label value must be UTF-8 or
/// Prometheus refuses the whole scrape, and machine ids come from whoever writes on the domain.
std::string valid_utf8(const char* s);

class Fleet : public prometheus::Collectable {
 public:
  /// `only_machine`: empty for every machine of the domain.
  explicit Fleet(std::string only_machine = {}) : only_(std::move(only_machine)) {}

  void on_state(const akfilc_dds_ControllerState& s);
  /// The state instance of `machine_id` is no longer alive (its writer left or disposed it).
  void on_state_gone(const char* machine_id);
  void on_status(const akfilc_dds_TrialStatus& s);
  void on_loop(const akfilc_dds_LoopStats& s);

  /// The metric families of every machine (metrics.cpp), for the HTTP server at each scrape.
  std::vector<prometheus::MetricFamily> Collect() const override;

  std::size_t machines() const;

  /// Bounds on what a writer on the domain can make this process keep: samples of a machine or
  /// an axis beyond them are dropped and counted (akfilc_exporter_dropped_samples_total).
  static constexpr std::size_t kMaxMachines = 4096;
  static constexpr std::size_t kMaxAxesPerMachine = 64;

 private:
  /// The machine's entry, or null when the exporter is not after it. Mutex held.
  MachineMetrics* machine(const char* machine_id);

  std::string only_;
  mutable std::mutex mutex_;
  std::map<std::string, MachineMetrics> machines_;
  std::uint64_t received_[3] = {};  ///< samples taken: state, trial_status, loop_stats
  std::uint64_t dropped_ = 0;       ///< beyond kMaxMachines or kMaxAxesPerMachine
};

}  // namespace akfilc::apps::exporter
