#pragma once
// The daemon's DDS side: one ordinary thread that owns every DDS call of akf-ilcd.
//
//   main thread --post_state / post_trial--> [bounded queue] --> DDS thread --> dds_write
//   loop thread --relaxed atomics (LoopStats)-------------------> DDS thread (every stats_period)
//   akfilc/command --> DDS thread: CommandGate (validate, de-duplicate, rate-limit) --> reply
//
// The loop thread never calls DDS and is never called by it: statistics are read from its
// atomics. post_* never wait for the network (they queue and wake the thread; a full queue drops
// the oldest trace first). Commands are answered on akfilc/command_reply with accepted or
// rejected and why, as ops::CommandGate decides (include/akfilc/ops/command_gate.hpp; each DDS
// writer is one of its writers); what it leaves out of the log is counted, see ServiceCounters.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/ops/command_gate.hpp>
#include <akfilc/runtime/loop_stats.hpp>

namespace akfilc::ops {

/// The controller's state as the monitor sees it.
struct StateSnapshot {
  daemon::Lifecycle state = daemon::Lifecycle::init;
  std::int64_t trial = 0;
  std::int64_t trials_planned = -1;
  bool paused = false;
  daemon::FaultReason fault = daemon::FaultReason::none;
  int fault_axis = -1;
  std::uint16_t emcy_code = 0;
  double fault_value = 0.0;
  daemon::PersistStatus persist;  ///< the learned state against the state file
};

/// What the DDS thread did since start; published on akfilc/loop_stats (LoopStats.service).
/// Every command taken for this machine counts once in `commands` and in exactly one of the five
/// that follow it; a command for another machine id only in `ignored`.
struct ServiceCounters {
  std::uint64_t commands = 0;          ///< for this machine, each answered once
  std::uint64_t accepted = 0;          ///< the controller accepted it
  std::uint64_t rejected_invalid = 0;  ///< malformed: request id, kind or start's trial count
  std::uint64_t rejected_refused = 0;  ///< well formed, refused by the controller in its state
  std::uint64_t rate_limited = 0;      ///< more than 20 a second from the same DDS writer
  std::uint64_t duplicates = 0;        ///< a request id answered before: the same reply again
  std::uint64_t ignored = 0;           ///< for another machine id: not answered
  std::uint64_t written = 0;           ///< samples written (every topic, replies included)
  std::uint64_t dropped = 0;           ///< samples dropped because the queue was full
  std::uint64_t write_errors = 0;      ///< dds_write failed

  std::uint64_t rejected() const noexcept {
    return rejected_invalid + rejected_refused + rate_limited;
  }
};

class StatusService {
 public:
  /// Creates the participant, topics, writers and the command reader (throws dds::DdsError with
  /// the configuration file named when Cyclone refuses), then starts the thread.
  StatusService(const daemon::DaemonConfig& config, const runtime::LoopStats& stats,
                CommandHandler handler, std::string version);
  /// Writes what is queued and the final statistics, waits for their acknowledgements (at most
  /// 0.3 s), stops; writers that a reader has not acknowledged then linger 0.1 s each.
  ~StatusService();
  StatusService(const StatusService&) = delete;
  StatusService& operator=(const StatusService&) = delete;

  void post_state(const StateSnapshot& s);
  /// A completed trial: its status per axis, the loop statistics, and (if dds.traces) its trace.
  void post_trial(const daemon::TrialReport& r, std::vector<daemon::Controller::Trace> traces);
  /// A write of the learned state failed (main thread): counted in LoopStats.persist_failures, so
  /// that an operator's alert sees what otherwise only the log says.
  void count_persist_failure();
  /// A snapshot of the counters (any thread; e.g. for the daemon's summary at exit).
  ServiceCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace akfilc::ops
