#pragma once
// Runs trials through a CanMaster the way the controller will (home, SYNC #0 -> y(0), then per
// sample: drive command, SYNC, feedback), and computes the same trials offline on the plant
// simulator, so that tests can compare them bit for bit.

#include <cmath>
#include <time.h>
#include <vector>

#include <akfilc/drive/can_master.hpp>
#include <akfilc/plant/plant.hpp>
#include <akfilc/simulation/drive_sim.hpp>

namespace akfilc::test {

/// The input of trial i, axis j, sample k (drive-command units): smooth and different per trial.
inline double test_input(int trial, int axis, int k, int samples) {
  return (8.0 + 4.0 * axis) * std::sin(2.0 * M_PI * k / samples + 0.3 * trial) + 0.5 * trial;
}

/// The positions (encoder counts) of one trial: [axis][k], k = 0..N.
using TrialCounts = std::vector<std::vector<std::int32_t>>;

/// Offline: the plant simulator with the inputs quantised exactly as the bus quantises them.
/// step: the command's units per count (command_step; in csp, position_step).
inline std::vector<std::int32_t> offline_trial(const drive::DriveAxisConfig& a, std::uint64_t seed,
                                               int trial, int axis, int samples, double step = 0) {
  if (step == 0) step = a.command_step;
  AxisPlant plant(a.plant, seed, a.plant_index);
  std::vector<std::int32_t> out;
  auto counts = [&](double y) {
    return static_cast<std::int32_t>(std::round(y / a.position_step));
  };
  out.push_back(counts(plant.begin_trial(trial).measured));
  for (int k = 0; k < samples; ++k) {
    const double c = std::round(test_input(trial, axis, k, samples) / step);
    out.push_back(counts(plant.step(c * step).measured));
  }
  return out;
}

/// Waits (polling) until every axis has fresh feedback, a fault, or the timeout.
inline bool wait_fresh(drive::CanMaster& m, double timeout) {
  const double t0 = drive::monotonic_seconds();
  while (drive::monotonic_seconds() - t0 < timeout) {
    m.poll(drive::monotonic_seconds());
    if (m.all_fresh()) return true;
    if (m.faulted()) return false;
    struct timespec ts {
      0, 200000
    };
    nanosleep(&ts, nullptr);
  }
  return false;
}

inline void sleep_until(double t) {
  const double dt = t - drive::monotonic_seconds();
  if (dt <= 0) return;
  struct timespec ts {
    static_cast<time_t>(dt), static_cast<long>((dt - std::floor(dt)) * 1e9)
  };
  nanosleep(&ts, nullptr);
}

/// Runs `trials` trials of N samples at `period` s per SYNC. Returns false (and stops) on a fault
/// or when feedback does not arrive within `wait` s of a SYNC.
inline bool run_trials(drive::CanMaster& m, int trials, int samples, double period, double wait,
                       std::vector<TrialCounts>& out) {
  const std::size_t n_axes = m.axes();
  for (int i = 0; i < trials; ++i) {
    TrialCounts t(n_axes);
    m.home(drive::monotonic_seconds());
    m.send_sync();
    if (!wait_fresh(m, wait)) return false;
    for (std::size_t j = 0; j < n_axes; ++j) t[j].push_back(m.feedback(j).counts);
    m.take_feedback();
    double next = drive::monotonic_seconds();
    double u[drive::kMaxAxes] = {};
    for (int k = 0; k < samples; ++k) {
      next += period;
      sleep_until(next);
      for (std::size_t j = 0; j < n_axes; ++j)
        u[j] = test_input(i, static_cast<int>(j), k, samples);
      m.send_commands(u);
      m.send_sync();
      if (!wait_fresh(m, wait)) return false;
      m.check_heartbeats(drive::monotonic_seconds());
      if (m.faulted()) return false;
      for (std::size_t j = 0; j < n_axes; ++j) t[j].push_back(m.feedback(j).counts);
      m.take_feedback();
    }
    out.push_back(std::move(t));
  }
  return true;
}

/// The default two-axis set-up of config/drive-sim.yaml, as master and drive configurations.
inline drive::MasterConfig master_config(const drive::DriveSimConfig& d, double heartbeat_timeout) {
  drive::MasterConfig m;
  for (const auto& a : d.axes) {
    drive::MasterAxisConfig x;
    x.name = a.name;
    x.node = a.node;
    x.position_step = a.position_step;
    x.command_step = a.command_step;
    m.axes.push_back(x);
  }
  m.heartbeat_timeout = heartbeat_timeout;
  m.heartbeat_producer = d.heartbeat_period;  // what the drives would produce unconfigured
  return m;
}

}  // namespace akfilc::test
