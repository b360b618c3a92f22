#pragma once
// Runs the daemon's Controller in-process against the simulated drives on the in-memory bus,
// with a spy endpoint that records every frame on the bus (what candump would show). The drives
// run in lockstep with the loop (lockstep_drives.hpp): a sample is missing only when a test's
// fault injection lost it, never because the machine was busy.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../support/lockstep_drives.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/runtime/realtime.hpp>
#include <akfilc/simulation/drive_sim.hpp>

namespace akfilc::test {

/// config/default.yaml at 1 kHz (the plant is SYNC-driven: the period changes nothing but the
/// wall time) with its own state directory.
inline daemon::DaemonConfig fast_config(const std::string& state_dir, int trials) {
  daemon::DaemonConfig c =
      daemon::load_daemon_config(std::string(AKFILC_SOURCE_DIR) + "/config/default.yaml");
  c.trial.period = 0.001;
  c.trial.trials = trials;
  c.state_dir = state_dir;
  // SCHED_FIFO where permitted (root, CI), as the daemon runs: at 1 kHz on a loaded 2-core machine
  // ordinary threads miss ticks, which these tests would count as missing feedback. Refused
  // (no CAP_SYS_NICE): ordinary threads, and the timing-sensitive bounds may then be missed.
  c.realtime.priority = 20;
  c.realtime.lock_memory = false;
  return c;
}

inline std::string fresh_dir(const std::string& name) {
  const auto d = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(d);
  return d.string();
}

/// A configuration written as `yaml` into dir/name and loaded, run as test::fast_config runs
/// (SCHED_FIFO 20, no mlockall), with `trials` trials and its state in dir/state.
inline daemon::DaemonConfig written_config(const std::string& dir, const std::string& name,
                                           const std::string& yaml, int trials) {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ofstream(path) << yaml;
  daemon::DaemonConfig c = daemon::load_daemon_config(path);
  c.trial.trials = trials;
  c.state_dir = dir + "/state";
  c.realtime.priority = 20;
  c.realtime.lock_memory = false;
  return c;
}

/// Mean MAE of one axis over the reports from index `from` on.
inline double mean_mae(const std::vector<daemon::TrialReport>& r, std::size_t axis,
                       std::size_t from) {
  double s = 0;
  for (std::size_t i = from; i < r.size(); ++i) s += r[i].mae[axis];
  return s / static_cast<double>(r.size() - from);
}

class Harness {
 public:
  /// record_frames: keep every frame on the bus for frames() (off for long runs: it grows).
  Harness(const daemon::DaemonConfig& cfg, const persistence::LearningState* restored,
          daemon::LoopHooks hooks = {}, bool record_frames = true)
      : bus_(4096),
        master_ep_(bus_.connect()),
        lockstep_(*master_ep_, drives_, kLockstepMaxWait),
        sim_ep_(bus_.connect()),
        spy_ep_(bus_.connect()) {
    restart_drives(cfg, static_cast<int>(restored != nullptr ? restored->next_trial : 0));
    record_frames_ = record_frames;
    spy_thread_ = std::thread([this, record_frames] {
      can::Frame f;
      while (!stop_) {
        if (!spy_ep_->receive(f, std::chrono::milliseconds(20)) && record_frames) {
          std::lock_guard<std::mutex> lock(m_);
          frames_.push_back(f);
          if (from_controller(f)) ++controller_frames_;
        }
      }
    });
    ctl_ = std::make_unique<daemon::Controller>(cfg, lockstep_, restored, hooks);
  }
  ~Harness() {
    ctl_->request_stop();
    ctl_->join();
    stop_ = true;
    kill_drives();
    spy_thread_.join();
  }
  daemon::Controller& ctl() { return *ctl_; }

  /// The drives' process dies: nothing more from them (heartbeat, TPDO), as after a kill -9.
  void kill_drives() { drives_.stop(); }
  /// A new drive process (fresh nodes: boot-up, pre-operational), starting at `first_trial`.
  void restart_drives(const daemon::DaemonConfig& cfg, int first_trial) {
    kill_drives();
    drive::DriveSimConfig sc = cfg.bus.simulation;
    sc.first_trial = first_trial;
    sim_ = std::make_unique<drive::DriveSimulator>(sc);
    sim_ep_ = bus_.connect();  // as a new process opens a new socket: nothing stale queued
    // The drives answer each SYNC at once on a real bus: just below the loop's priority.
    const int prio = cfg.realtime.priority;
    drives_.start(*sim_, *sim_ep_, prio > 1 ? prio - 1 : 0);
  }
  /// A frame from a third node, e.g. an error frame (the bus reports bus-off to every endpoint).
  void inject(const can::Frame& f) { (void)spy_ep_->send(f); }
  /// false: wait() leaves a Fault alone (for reset-fault), instead of stopping as akf-ilcd's
  /// on_fault: exit does.
  void stop_on_fault(bool v) { stop_on_fault_ = v; }

  /// Runs until done() or the timeout; collects the reports.
  std::vector<daemon::TrialReport> run(double timeout_s = 60.0) {
    ctl_->start();
    return wait(timeout_s);
  }
  /// Until done(), or `timeout_s` with no new report or event (a hang, not a slow machine: a
  /// busy machine makes trials slower, not fewer), or ten times that in all.
  std::vector<daemon::TrialReport> wait(double timeout_s = 60.0) {
    using clock = std::chrono::steady_clock;
    const auto quiet = std::chrono::duration<double>(timeout_s);
    const auto give_up = clock::now() + 10 * quiet;
    auto last_news = clock::now();
    while (!ctl_->done() && clock::now() - last_news < quiet && clock::now() < give_up) {
      if (stop_on_fault_ && ctl_->state() == daemon::Lifecycle::fault)
        ctl_->request_stop();  // as akf-ilcd does with on_fault: exit
      const std::size_t seen = reports_.size() + events_.size();
      drain();
      if (reports_.size() + events_.size() != seen) last_news = clock::now();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ctl_->request_stop();
    ctl_->join();
    drain();
    return reports_;
  }
  void drain() {
    daemon::TrialReport r;
    while (ctl_->pop_report(r)) reports_.push_back(r);
    daemon::Event e;
    while (ctl_->pop_event(e)) events_.push_back(e);
  }
  const std::vector<daemon::Event>& events() const { return events_; }
  /// Every frame on the bus so far: at least those the controller had sent when called (the
  /// spy may still hold some in its queue when a test looks right after a state change).
  std::vector<can::Frame> frames() {
    const std::uint64_t sent = master_ep_->status().frames_sent;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(m_);
        // (A frame the spy's full queue dropped never arrives: then as far as it got.)
        if (!record_frames_ || controller_frames_ >= sent || spy_ep_->status().rx_dropped > 0 ||
            std::chrono::steady_clock::now() > give_up)
          return frames_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  const drive::DriveSimulator& sim() const { return *sim_; }
  /// SYNCs the live drives had not taken within kLockstepMaxWait (the sample is then missing).
  std::uint64_t lockstep_timeouts() const { return lockstep_.timeouts(); }

 private:
  can::InMemoryBus bus_;
  // Reached only if the drive thread hangs. A live one can be held off for seconds: under ASan on
  // two cores, two tests' SCHED_FIFO loops overrunning at 1 kHz starve the ordinary threads.
  static constexpr std::chrono::seconds kLockstepMaxWait{30};
  std::unique_ptr<can::InMemoryEndpoint> master_ep_;
  DriveThread drives_;
  LockstepBus lockstep_;
  std::unique_ptr<can::InMemoryEndpoint> sim_ep_, spy_ep_;
  std::unique_ptr<drive::DriveSimulator> sim_;
  std::atomic<bool> stop_{false};
  bool stop_on_fault_ = true;
  std::thread spy_thread_;
  // What the controller sends (the master's side of the protocol), as the spy decodes it.
  static bool from_controller(const can::Frame& f) {
    namespace co = can::canopen;
    const co::DecodeResult r = co::decode(f);
    const auto* sdo = r.get<co::Sdo>();
    return r.get<co::Nmt>() || r.get<co::Sync>() || r.get<co::Rpdo1>() || (sdo && sdo->to_server);
  }
  std::mutex m_;
  std::vector<can::Frame> frames_;
  std::uint64_t controller_frames_ = 0;  // guarded by m_
  bool record_frames_ = true;
  std::unique_ptr<daemon::Controller> ctl_;
  std::vector<daemon::TrialReport> reports_;
  std::vector<daemon::Event> events_;
};

}  // namespace akfilc::test
