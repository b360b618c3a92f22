#pragma once
// The master and the simulated drives on one in-memory bus, stepped in one thread on simulated
// time (10 ms a step), so that no test timing depends on the machine's load; a spy records every
// frame the bus carried.

#include <memory>
#include <string>
#include <vector>

#include "trial_harness.hpp"
#include <akfilc/can/in_memory_bus.hpp>

namespace akfilc::test {

using drive::CanMaster;
using drive::DriveSimConfig;
using drive::DriveSimulator;
using drive::MasterConfig;

inline DriveSimConfig sim_config() {
  return drive::load_drive_sim_config(std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml")
      .config;
}

// Master and drives on one in-memory bus, advanced 10 ms per step; a spy records every frame.
class Bench {
 public:
  explicit Bench(const DriveSimConfig& sim, MasterConfig m = {}, bool boot = true)
      : bus_(4096),
        master_ep_(bus_.connect()),
        sim_ep_(bus_.connect()),
        spy_(bus_.connect()),
        sim_(sim),
        master_(*master_ep_, fill(std::move(m), sim)) {
    if (boot) sim_.boot(*sim_ep_, t_);
    booted_ = boot;
  }
  static MasterConfig fill(MasterConfig m, const DriveSimConfig& sim) {
    if (m.axes.empty()) m = master_config(sim, 0.5);
    m.sdo = {0.05, 2};
    return m;
  }
  /// Steps until the bring-up is done or failed; boots the drives at `boot_at` s if not yet.
  CanMaster::BringUp bring_up(double timeout, double boot_at = 0.0) {
    master_.begin_bring_up(t_, timeout);
    for (int i = 0; i < 100000; ++i) {
      if (!booted_ && t_ >= boot_at) {
        sim_.boot(*sim_ep_, t_);
        booted_ = true;
      }
      master_.poll(t_);
      const CanMaster::BringUp r = master_.bring_up_step(t_);
      if (r != CanMaster::BringUp::pending) return r;
      deliver();
    }
    return CanMaster::BringUp::pending;
  }
  /// Steps a homing before a trial (as the loop's ticks do) until it is done or failed.
  CanMaster::Homing home(int max_ticks = 100000) {
    master_.begin_homing(t_);
    for (int i = 0; i < max_ticks; ++i) {
      master_.poll(t_);
      const CanMaster::Homing r = master_.homing_step(t_);
      deliver();  // done: the last commands reach the drives before SYNC #0, as in the loop
      if (r != CanMaster::Homing::pending) return r;
    }
    return CanMaster::Homing::pending;
  }
  /// The drives take every frame sent so far, then 10 ms pass.
  void deliver() {
    can::Frame f;
    while (booted_ && !sim_ep_->receive(f, std::chrono::nanoseconds(0)))
      sim_.on_frame(f, *sim_ep_, t_);
    if (booted_) sim_.on_time(*sim_ep_, t_);
    t_ += 0.01;
  }
  double now() const { return t_; }
  std::vector<can::Frame> frames() {
    can::Frame f;
    while (!spy_->receive(f, std::chrono::nanoseconds(0))) frames_.push_back(f);
    return frames_;
  }
  /// Frames that could move a drive: NMT start, RPDO1, SYNC.
  std::size_t motion_frames() {
    std::size_t n = 0;
    for (const auto& f : frames()) {
      namespace co = can::canopen;
      const co::DecodeResult r = co::decode(f);
      if (r.get<co::Sync>() || r.get<co::Rpdo1>()) ++n;
      if (const auto* m = r.get<co::Nmt>(); m && m->command == co::NmtCommand::start) ++n;
    }
    return n;
  }
  CanMaster& master() { return master_; }
  DriveSimulator& sim() { return sim_; }

 private:
  can::InMemoryBus bus_;
  std::unique_ptr<can::InMemoryEndpoint> master_ep_, sim_ep_, spy_;
  DriveSimulator sim_;
  CanMaster master_;
  double t_ = 100.0;
  bool booted_ = false;
  std::vector<can::Frame> frames_;
};

}  // namespace akfilc::test
