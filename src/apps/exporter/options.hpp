#pragma once
// akf-ilc-exporter's command line.

#include <string>

#include "../cli.hpp"

namespace akfilc::apps::exporter {

struct Options : DdsTarget {
  std::string listen = "127.0.0.1:9641";  ///< ADDRESS:PORT of /metrics; port 0: any free one
};

/// The command line; --help and usage errors exit here (0 and 2).
Options parse(int argc, char** argv);

}  // namespace akfilc::apps::exporter
