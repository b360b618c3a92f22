// akf-ilc-exporter: every akf-ilcd of a DDS domain as Prometheus metrics (src/apps/exporter/,
// docs/operations.md "Prometheus"). Its own program rather than a mode of akf-ilc-monitor: it is
// a service that runs for months and listens on a TCP port (prometheus-cpp's HTTP server),
// while the monitor is a terminal tool with exit conditions and no socket; so the monitor, like
// the daemon, keeps no listening socket and no HTTP library.
//
// The daemon is only read over DDS: a slow or stuck scraper never reaches it.

#include <atomic>
#include <iostream>
#include <memory>
#include <prometheus/exposer.h>
#include <signal.h>
#include <thread>

#include "exporter/fleet.hpp"
#include "exporter/options.hpp"
#include "exporter/reader.hpp"
#include <akfilc/dds/domain.hpp>

namespace dds = akfilc::dds;
namespace exporter = akfilc::apps::exporter;

namespace {

/// The HTTP server on `listen`, or nullptr with the reason on stderr.
std::unique_ptr<prometheus::Exposer> serve(const std::string& listen,
                                           const std::shared_ptr<exporter::Fleet>& fleet) {
  std::unique_ptr<prometheus::Exposer> http;
  try {
    // One thread: a scrape is a copy of the picture under a mutex, and Prometheus scrapes one at
    // a time.
    http = std::make_unique<prometheus::Exposer>(listen, 1);
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-exporter: cannot listen on " << listen << ": " << e.what() << "\n";
    return nullptr;
  }
  http->RegisterCollectable(fleet);
  return http;
}

}  // namespace

int main(int argc, char** argv) {
  const exporter::Options opt = exporter::parse(argc, argv);

  // SIGINT/SIGTERM are taken by one thread (sigtimedwait), which wakes the waitset: every thread,
  // Cyclone's and the HTTP server's included, inherits the blocked mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  try {
    dds::Participant participant(opt.domain, opt.dds_config);
    auto fleet = std::make_shared<exporter::Fleet>(opt.machine);
    exporter::FleetReader reader(participant.get(), *fleet);
    const auto http = serve(opt.listen, fleet);
    if (!http) return 2;
    const auto ports = http->GetListeningPorts();
    const std::string host = opt.listen.substr(0, opt.listen.rfind(':'));
    // For scripts (and tests): where to scrape, once the readers exist.
    std::cerr << "akf-ilc-exporter: serving http://" << host << ":"
              << (ports.empty() ? 0 : ports.front()) << "/metrics for DDS domain " << opt.domain
              << (opt.dds_config.empty() ? "" : " (" + opt.dds_config + ")") << std::endl;
    std::atomic<bool> finished{false};
    std::thread waiter([&] {
      const timespec tick{0, 100000000};
      while (!finished.load()) {
        siginfo_t info{};
        if (sigtimedwait(&signals, &info, &tick) > 0) reader.interrupt();
      }
    });
    reader.run();
    finished = true;
    waiter.join();
  } catch (const dds::DdsError& e) {
    std::cerr << "akf-ilc-exporter: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-exporter: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
