// akf-ilc-monitor: watches akf-ilcd daemons over DDS (akfilc/state, trial_status, loop_stats and
// command_reply; src/dds/akfilc.idl). See the usage in monitor/options.cpp and docs/operations.md
// ("DDS: status and commands").
//
// On a terminal it redraws a live view (ANSI clear and redraw, no curses); otherwise it prints one
// plain line per sample, or with --json one JSON object per sample (include/akfilc/dds/json.hpp).
// Late joiners get the current picture at once: the state, trial status and loop statistics are
// transient-local, so the last sample of every machine (and axis) arrives on discovery.

#include <atomic>
#include <iostream>
#include <signal.h>
#include <thread>

#include "monitor/monitor.hpp"
#include "monitor/options.hpp"
#include <akfilc/dds/domain.hpp>

namespace dds = akfilc::dds;
using akfilc::apps::monitor::Monitor;
using akfilc::apps::monitor::Options;

int main(int argc, char** argv) {
  const Options opt = akfilc::apps::monitor::parse(argc, argv);

  // SIGINT/SIGTERM are taken by one thread (sigtimedwait), which wakes the waitset: every thread,
  // Cyclone's included, inherits the blocked mask, so none is interrupted in a DDS call. A reader
  // that closes the pipe must not kill us before the plot is written: EPIPE ends the run instead.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  int rc = 0;
  try {
    dds::Participant participant(opt.domain, opt.dds_config);
    Monitor monitor(opt, participant.get());
    std::atomic<bool> finished{false};
    std::thread waiter([&] {
      const timespec tick{0, 100000000};
      while (!finished.load()) {
        siginfo_t info{};
        if (sigtimedwait(&signals, &info, &tick) > 0) monitor.interrupt();
      }
    });
    // For scripts (and tests) that must not start the daemon before the readers exist.
    std::cerr << "akf-ilc-monitor: listening on domain " << opt.domain
              << (opt.dds_config.empty() ? "" : " (" + opt.dds_config + ")") << "\n";
    rc = monitor.run();
    finished = true;
    waiter.join();
  } catch (const dds::DdsError& e) {
    std::cerr << "akf-ilc-monitor: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-monitor: " << e.what() << "\n";
    return 1;
  }
  return rc;
}
