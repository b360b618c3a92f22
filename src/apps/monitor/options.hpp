#pragma once
// akf-ilc-monitor's command line.

#include <optional>
#include <string>

#include "../cli.hpp"
#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::monitor {

struct Options : DdsTarget {
  bool json = false;
  bool plain = false;
  std::string plot;
  double duration = -1.0;
  long count = -1;
  std::optional<akfilc_dds_Lifecycle> until_state;
};

/// The command line; --help and usage errors exit here (0 and 2).
Options parse(int argc, char** argv);

}  // namespace akfilc::apps::monitor
