// akf-ilc-ctl: sends one operator command to an akf-ilcd over DDS (akfilc/command) and waits for
// its reply (akfilc/command_reply). See kUsage below; the protocol is in
// include/akfilc/dds/client.hpp, the daemon's side in src/ops/status_service.cpp.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <getopt.h>
#include <iostream>
#include <pwd.h>
#include <string>
#include <unistd.h>

#include "cli.hpp"
#include <akfilc/dds/client.hpp>
#include <akfilc/dds/domain.hpp>

namespace dds = akfilc::dds;

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-ctl [--domain N] [--dds-config FILE] [--machine ID] [--timeout S]\n"
    "                   [--sender NAME] [--verbose] COMMAND\n"
    "COMMAND: start N | pause | resume | stop | reset-learning | reset-fault\n"
    "  start N          run N more trials (at home: Idle, Paused or Finished)\n"
    "  pause            hold at home after the trial in progress\n"
    "  resume           continue after a pause\n"
    "  stop             quick-stop and disable the drives; the daemon exits (learned state kept)\n"
    "  reset-learning   back to the nominal models at trial 0 (only at home); then start N\n"
    "  reset-fault      (this akf-ilcd version refuses it: a faulted daemon exits)\n"
    "  --domain N         DDS domain id (default 0; akf-ilcd's dds.domain_id)\n"
    "  --dds-config FILE  Cyclone DDS XML (default: Cyclone's defaults / CYCLONEDDS_URI)\n"
    "  --machine ID       the daemon's machine_id; default: the only daemon whose state is\n"
    "                     visible on the domain (an error if there are several)\n"
    "  --timeout S        for finding the daemon, matching and the reply in all (default 5 s);\n"
    "                     the command is sent once more, with the same request id, at half of it\n"
    "  --sender NAME      who sends it, for the daemon's log (default: akf-ilc-ctl USER@HOST)\n"
    "  --verbose          the request id and the timings on stderr\n"
    "Exit status: 0 accepted; 1 rejected (the reason is printed); 2 bad command line, DDS\n"
    "configuration refused, or several daemons and no --machine; 3 no daemon found or no reply\n"
    "within the timeout.\n";

[[noreturn]] void usage_error(const std::string& what) {
  akfilc::apps::usage_exit("akf-ilc-ctl", what, kUsage);
}

std::string default_sender() {
  std::string user;
  if (const passwd* pw = getpwuid(geteuid()); pw != nullptr && pw->pw_name != nullptr) {
    user = pw->pw_name;
  } else if (const char* u = std::getenv("USER"); u != nullptr) {
    user = u;
  } else {
    user = std::to_string(geteuid());
  }
  char host[65] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "?");
  return "akf-ilc-ctl " + user + "@" + host;
}

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g s", s);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  enum : int { kDomain = 1000, kConfig, kMachine, kTimeout, kSender, kVerbose, kHelp };
  static const option options[] = {{"domain", required_argument, nullptr, kDomain},
                                   {"dds-config", required_argument, nullptr, kConfig},
                                   {"machine", required_argument, nullptr, kMachine},
                                   {"timeout", required_argument, nullptr, kTimeout},
                                   {"sender", required_argument, nullptr, kSender},
                                   {"verbose", no_argument, nullptr, kVerbose},
                                   {"help", no_argument, nullptr, kHelp},
                                   {nullptr, 0, nullptr, 0}};
  int domain = 0;
  std::string dds_config, machine, sender;
  double timeout = 5.0;
  bool verbose = false;
  opterr = 0;
  int c = 0;
  // "+": options end at the command, so that nothing after it is taken for one.
  while ((c = getopt_long(argc, argv, "+", options, nullptr)) != -1) {
    char* end = nullptr;
    switch (c) {
      case kDomain: {
        const long v = std::strtol(optarg, &end, 10);
        if (end == optarg || *end != '\0' || v < 0 || v > 232)
          usage_error(std::string("--domain: expected 0..232, got '") + optarg + "'");
        domain = static_cast<int>(v);
        break;
      }
      case kConfig:
        dds_config = optarg;
        break;
      case kMachine:
        machine = optarg;
        if (machine.empty()) usage_error("--machine: expected a machine id");
        break;
      case kTimeout:
        timeout = std::strtod(optarg, &end);
        if (end == optarg || *end != '\0' || !(timeout > 0 && timeout <= 3600))
          usage_error(std::string("--timeout: expected seconds in (0, 3600], got '") + optarg +
                      "'");
        break;
      case kSender:
        sender = optarg;
        break;
      case kVerbose:
        verbose = true;
        break;
      case kHelp:
        std::cout << kUsage;
        return 0;
      default:
        usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    }
  }
  if (optind >= argc) usage_error("expected a command");
  const std::string name = argv[optind++];
  dds::CommandRequest req;
  if (!dds::command_from_string(name, req.kind)) usage_error("unknown command '" + name + "'");
  if (req.kind == akfilc_dds_START) {
    if (optind >= argc) usage_error("start: expected the number of trials");
    char* end = nullptr;
    const char* n = argv[optind++];
    const long long v = std::strtoll(n, &end, 10);
    if (end == n || *end != '\0' || v < 1 || v > 100000000)
      usage_error(std::string("start: expected a number of trials in 1..100000000, got '") + n +
                  "'");
    req.trials = v;
  }
  if (optind < argc) usage_error(std::string("unexpected argument '") + argv[optind] + "'");
  req.sender = sender.empty() ? default_sender() : sender;

  try {
    dds::Participant participant(domain, dds_config);
    dds::CommandClient client(participant.get());
    const auto t0 = std::chrono::steady_clock::now();
    const auto left = [&] {
      return timeout - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    const std::string where =
        "domain " + std::to_string(domain) + (dds_config.empty() ? "" : " (" + dds_config + ")");
    dds::DaemonInfo target;
    if (machine.empty()) {
      // The machine is found rather than assumed: with one daemon on the domain (the usual case
      // on a controller) nothing needs naming, and with several none is guessed.
      const auto seen = client.discover(timeout, 0.3);
      if (seen.empty()) {
        std::cerr << "akf-ilc-ctl: no akf-ilcd's state seen on " << where << " within "
                  << seconds_text(timeout)
                  << ": is it running, with dds.enabled, the same domain and DDS configuration?\n";
        return 3;
      }
      if (seen.size() > 1) {
        std::cerr << "akf-ilc-ctl: several daemons on " << where << ":";
        for (const auto& d : seen)
          std::cerr << " " << d.machine_id << " (" << dds::to_string(d.state) << ")";
        std::cerr << "; name one with --machine\n";
        return 2;
      }
      target = seen.front();
    } else {
      const auto found = client.find(machine, std::max(left(), 0.0));
      if (!found) {
        const auto seen = client.discover(0.0, 0.0);
        std::cerr << "akf-ilc-ctl: no akf-ilcd with machine id '" << machine << "' seen on "
                  << where << " within " << seconds_text(timeout);
        if (!seen.empty()) {
          std::cerr << " (seen:";
          for (const auto& d : seen) std::cerr << " " << d.machine_id;
          std::cerr << ")";
        }
        std::cerr << "\n";
        return 3;
      }
      target = *found;
    }
    req.machine_id = target.machine_id;

    const dds::CommandOutcome r = client.send(req, &target, std::max(left(), 0.0));
    if (verbose) {
      std::fprintf(stderr,
                   "akf-ilc-ctl: request id %s, endpoints matched after %.1f ms, written %d "
                   "time(s), reply after %.1f ms\n",
                   r.request_id.c_str(), r.match_s * 1e3, r.writes, r.reply_s * 1e3);
    }
    const std::string cmd =
        name + (req.kind == akfilc_dds_START ? " " + std::to_string(req.trials) : "");
    switch (r.status) {
      case dds::CommandOutcome::Status::accepted:
        std::cout << target.machine_id << ": " << cmd << " accepted: " << r.reason << " (state "
                  << dds::to_string(r.state) << ")\n";
        return 0;
      case dds::CommandOutcome::Status::rejected:
        std::cerr << "akf-ilc-ctl: " << target.machine_id << " rejected " << cmd << ": " << r.reason
                  << " (state " << dds::to_string(r.state) << ")\n";
        return 1;
      case dds::CommandOutcome::Status::no_daemon:
        std::cerr << "akf-ilc-ctl: " << target.machine_id << "'s command reader not matched on "
                  << where << " within " << seconds_text(timeout) << "\n";
        return 3;
      case dds::CommandOutcome::Status::no_reply:
        std::cerr << "akf-ilc-ctl: no reply from " << target.machine_id << " to " << cmd
                  << " within " << seconds_text(timeout) << " (sent " << r.writes
                  << " time(s), request id " << r.request_id
                  << "): it may or may not have been applied; see akf-ilc-monitor\n";
        return 3;
    }
  } catch (const dds::DdsError& e) {
    std::cerr << "akf-ilc-ctl: " << e.what() << "\n";
    return 2;
  }
  return 3;
}
