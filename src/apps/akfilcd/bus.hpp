#pragma once
// The daemon's CAN bus: in-process simulated drives on an in-memory bus, or SocketCAN. The one
// place that knows how either is assembled.

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include <akfilc/can/bus.hpp>
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/drive_sim.hpp>

namespace akfilc::apps::akfilcd {

/// The controller's end of the bus and, when simulated, the drives' thread on the other end.
/// Not movable: the drives' thread refers to its members.
class DaemonBus {
 public:
  DaemonBus() = default;
  DaemonBus(const DaemonBus&) = delete;
  DaemonBus& operator=(const DaemonBus&) = delete;
  /// Stops and joins the simulated drives.
  ~DaemonBus();

  can::Bus& bus() { return *bus_; }

 private:
  friend std::unique_ptr<DaemonBus> make_bus(const daemon::DaemonConfig&, std::int64_t);
  std::unique_ptr<can::InMemoryBus> memory_bus_;
  std::unique_ptr<can::Bus> bus_;
  std::unique_ptr<can::Bus> sim_endpoint_;
  std::unique_ptr<drive::DriveSimulator> sim_;
  std::atomic<bool> sim_stop_{false};
  std::thread sim_thread_;
};

/// The bus of cfg.bus; simulated drives start at `first_trial` (the trial the learner resumes at).
std::unique_ptr<DaemonBus> make_bus(const daemon::DaemonConfig& cfg, std::int64_t first_trial);

}  // namespace akfilc::apps::akfilcd
