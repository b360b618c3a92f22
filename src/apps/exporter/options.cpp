#include "options.hpp"

#include <arpa/inet.h>

namespace akfilc::apps::exporter {

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-exporter [--listen ADDRESS:PORT] [--domain N] [--dds-config FILE]\n"
    "                        [--machine ID]\n"
    "Serves the state, trials, loop statistics and DDS counters of every akf-ilcd on the DDS\n"
    "domain as Prometheus metrics at http://ADDRESS:PORT/metrics, labelled by machine_id and axis\n"
    "(docs/operations.md, \"Prometheus\"). akf-ilcd itself opens no socket.\n"
    "  --listen ADDR:PORT  where to serve /metrics (default 127.0.0.1:9641: this host only;\n"
    "                      0.0.0.0:9641 for every interface; port 0: any free one, printed)\n"
    "  --domain N          DDS domain id (default 0; akf-ilcd's dds.domain_id)\n"
    "  --dds-config FILE   Cyclone DDS XML configuration (default: CYCLONEDDS_URI if set, else\n"
    "                      akf-ilcd's shipped dds/loopback.xml; '' for Cyclone's defaults)\n"
    "  --machine ID        only this machine (default: every machine on the domain)\n"
    "  --help              this text\n"
    "  --version           the version and the git revision it was built from\n"
    "Exit status: 0 ended by SIGINT/SIGTERM; 1 a runtime error; 2 bad command line, DDS\n"
    "configuration, or an address it cannot listen on.\n";

const Cli kCli("akf-ilc-exporter", kUsage);

/// ADDRESS:PORT with a numeric IPv4 address and a port 0..65535, else a usage error.
std::string listen_address(const char* arg) {
  const std::string s = arg;
  const auto colon = s.rfind(':');
  in_addr addr{};
  long port = -1;
  if (colon == std::string::npos || inet_pton(AF_INET, s.substr(0, colon).c_str(), &addr) != 1 ||
      !parse_whole(s.substr(colon + 1).c_str(), port) || port < 0 || port > 65535) {
    kCli.usage_error("--listen: expected IPV4-ADDRESS:PORT (e.g. 127.0.0.1:9641), got '" + s + "'");
  }
  return s;
}

}  // namespace

Options parse(int argc, char** argv) {
  enum : int { kListen = 1000 };
  Options o;
  const int first =
      kCli.dds_options(argc, argv, o, {{"listen", kListen}}, [&](int c, const char* arg) {
        if (c == kListen) o.listen = listen_address(arg);
      });
  if (first < argc) kCli.usage_error(std::string("unexpected argument '") + argv[first] + "'");
  return o;
}

}  // namespace akfilc::apps::exporter
