#include "bus.hpp"

#include <pthread.h>
#include <sched.h>

#include <spdlog/spdlog.h>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::apps::akfilcd {

DaemonBus::~DaemonBus() {
  sim_stop_ = true;
  if (sim_thread_.joinable()) sim_thread_.join();
}

namespace {

// The controller's end of the in-process bus. Each frame sent records the CPU the loop thread
// is on (sched_getcpu: no system call), so that the drives' thread can follow it (run_drives).
class LoopSideBus final : public can::Bus {
 public:
  explicit LoopSideBus(std::unique_ptr<can::Bus> inner) : inner_(std::move(inner)) {}
  std::error_code send(const can::Frame& frame) noexcept override {
    loop_cpu_.store(sched_getcpu(), std::memory_order_relaxed);
    return inner_->send(frame);
  }
  std::error_code receive(can::Frame& frame, std::chrono::nanoseconds timeout) noexcept override {
    return inner_->receive(frame, timeout);
  }
  int fd() const noexcept override { return inner_->fd(); }
  can::BusStatus status() const noexcept override { return inner_->status(); }
  int loop_cpu() const noexcept { return loop_cpu_.load(std::memory_order_relaxed); }

 private:
  std::unique_ptr<can::Bus> inner_;
  std::atomic<int> loop_cpu_{-1};
};

// The in-process drives: DriveSimulator::run, on the loop's CPU. A drive answers a SYNC at once
// on a real bus; a thread of its own must first be scheduled. On another CPU that takes as long
// as any wake-up there (cyclictest's), so at 1 kHz the replies missed the next tick about as
// often as the loop itself woke late. On the loop's CPU, just below its priority, the drives run
// the moment the loop sleeps after its SYNC, which needs no preemption of anything.
void run_drives(drive::DriveSimulator& sim, can::Bus& bus, const std::atomic<bool>& stop,
                const LoopSideBus& loop_side, int priority) {
  const bool fifo = priority > 1 && runtime::apply_realtime({priority - 1, -1, false}).fifo;
  int cpu = -1;
  sim.run(bus, stop, [&] {
    // Only an RT thread gains by it: an ordinary one would still wait for the CPU's other work.
    if (const int c = loop_side.loop_cpu(); fifo && c >= 0 && c != cpu) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(c, &set);
      if (pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0) cpu = c;
    }
  });
}

}  // namespace

std::unique_ptr<DaemonBus> make_bus(const daemon::DaemonConfig& cfg, std::int64_t first_trial) {
  namespace canopen = can::canopen;
  auto b = std::make_unique<DaemonBus>();
  if (cfg.bus.backend == daemon::BusBackend::simulated) {
    b->memory_bus_ = std::make_unique<can::InMemoryBus>(1024);
    auto loop_side = std::make_unique<LoopSideBus>(b->memory_bus_->connect());
    const LoopSideBus* ls = loop_side.get();
    b->bus_ = std::move(loop_side);
    b->sim_endpoint_ = b->memory_bus_->connect();
    drive::DriveSimConfig sc = cfg.bus.simulation;
    sc.first_trial = static_cast<int>(first_trial);
    b->sim_ = std::make_unique<drive::DriveSimulator>(sc);
    const int priority = cfg.realtime.priority;
    b->sim_thread_ = std::thread([d = b.get(), ls, priority] {
      run_drives(*d->sim_, *d->sim_endpoint_, d->sim_stop_, *ls, priority);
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
