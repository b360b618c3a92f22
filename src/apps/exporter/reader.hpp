#pragma once
// akf-ilc-exporter's DDS side: readers of akfilc/state, trial_status and loop_stats (the QoS of
// src/dds/domain.cpp, histories of their own), everything they get handed to the Fleet. A state
// instance that is no longer alive (the daemon stopped and its writer left, or it died and its
// lease ran out) marks the machine down.

#include <atomic>

#include "fleet.hpp"
#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::exporter {

class FleetReader {
 public:
  /// The readers on `participant` (throws dds::DdsError when Cyclone refuses one).
  FleetReader(dds_entity_t participant, Fleet& fleet);
  FleetReader(const FleetReader&) = delete;
  FleetReader& operator=(const FleetReader&) = delete;

  /// Takes samples until interrupt().
  void run();
  /// Wakes run() to return (any thread).
  void interrupt();

 private:
  dds_entity_t make_reader(dds::TopicKind t, std::int32_t depth);
  void read_states();

  dds_entity_t participant_;
  Fleet& fleet_;
  dds_entity_t r_state_ = 0, r_status_ = 0, r_loop_ = 0, waitset_ = 0, guard_ = 0;
  std::atomic<bool> stop_{false};
  std::uint32_t states_cap_ = 256;  ///< machines read at once
};

}  // namespace akfilc::apps::exporter
