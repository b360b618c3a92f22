#pragma once
// The simulated drives on their own thread (SimThread), for the in-process protocol tests.
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <sys/wait.h>
#include <thread>

#include <gtest/gtest.h>

#include "trial_harness.hpp"
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/config/yaml_reader.hpp>

namespace akfilc::drive_protocol_test {

using namespace akfilc;
using namespace akfilc::drive;

inline DriveSimFile default_file() {
  return load_drive_sim_config(std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml");
}

// The simulated drives on their own thread, as they would be in their own process.
class SimThread {
 public:
  SimThread(can::InMemoryBus& bus, const DriveSimConfig& cfg) : sim_(cfg), ep_(bus.connect()) {
    thread_ = std::thread([this] { sim_.run(*ep_, stop_); });
  }
  ~SimThread() {
    stop_ = true;
    thread_.join();
  }
  const DriveSimulator& sim() const { return sim_; }

 private:
  DriveSimulator sim_;
  std::unique_ptr<can::InMemoryEndpoint> ep_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace akfilc::drive_protocol_test
