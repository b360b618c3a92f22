#pragma once
// akf-ilc-monitor's readers and output: the live view on a terminal, else a line or a JSON object
// per sample; the convergence chart at exit.

#include <memory>

#include "options.hpp"
#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::monitor {

class Monitor {
 public:
  /// The readers on `participant` (throws dds::DdsError when Cyclone refuses one).
  Monitor(const Options& o, dds_entity_t participant);
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  /// Wakes run() from another thread (the signal thread).
  void interrupt();
  /// Until an exit condition, a signal or a closed pipe; the exit status.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace akfilc::apps::monitor
