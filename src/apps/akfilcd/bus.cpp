#include "bus.hpp"

#include <spdlog/spdlog.h>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::apps::akfilcd {

DaemonBus::~DaemonBus() {
  sim_stop_ = true;
  if (sim_thread_.joinable()) sim_thread_.join();
}

std::unique_ptr<DaemonBus> make_bus(const daemon::DaemonConfig& cfg, std::int64_t first_trial) {
  namespace canopen = can::canopen;
  auto b = std::make_unique<DaemonBus>();
  if (cfg.bus.backend == daemon::BusBackend::simulated) {
    b->memory_bus_ = std::make_unique<can::InMemoryBus>(1024);
    b->bus_ = b->memory_bus_->connect();
    b->sim_endpoint_ = b->memory_bus_->connect();
    drive::DriveSimConfig sc = cfg.bus.simulation;
    sc.first_trial = static_cast<int>(first_trial);
    b->sim_ = std::make_unique<drive::DriveSimulator>(sc);
    const int priority = cfg.realtime.priority;
    b->sim_thread_ = std::thread([d = b.get(), priority] {
      // Drives answer a SYNC at once on a real bus; the in-process ones run just below the loop
      // (where SCHED_FIFO is permitted), or under load their replies miss the loop's next tick.
      if (priority > 1) runtime::apply_realtime({priority - 1, -1, false});
      d->sim_->run(*d->sim_endpoint_, d->sim_stop_);
    });
    spdlog::info("bus: in-process simulated drives (first trial {})", sc.first_trial);
    return b;
  }
  can::SocketCanOptions o;
  o.interface = cfg.bus.interface;
  // The controller hears each drive's TPDO1, heartbeat, EMCY and SDO responses, nothing else.
  for (const auto& a : cfg.axes) {
    const canopen::NodeId node(a.node);
    o.filters.push_back(can::Filter::exact(canopen::cob_id(canopen::kTpdo1Base, node)));
    o.filters.push_back(can::Filter::exact(canopen::cob_id(canopen::kHeartbeatBase, node)));
    o.filters.push_back(can::Filter::exact(canopen::cob_id(canopen::kEmcyBase, node)));
    o.filters.push_back(can::Filter::exact(canopen::cob_id(canopen::kSdoTxBase, node)));
  }
  b->bus_ = std::make_unique<can::SocketCanBus>(o);
  spdlog::info("bus: SocketCAN {}", cfg.bus.interface);
  return b;
}

}  // namespace akfilc::apps::akfilcd
