// akf-ilc-ctl: sends one operator command to an akf-ilcd over DDS (akfilc/command) and waits for
// its reply (akfilc/command_reply). See kUsage below; the protocol is in
// include/akfilc/dds/client.hpp, the daemon's side in src/ops/status_service.cpp.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <pwd.h>
#include <string>
#include <unistd.h>
#include <variant>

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
    "  reset-fault      in Fault (with trial.on_fault: wait): bring the drives up again and go\n"
    "                   on from the interrupted trial\n"
    "  --domain N         DDS domain id (default 0; akf-ilcd's dds.domain_id)\n"
    "  --dds-config FILE  Cyclone DDS XML (default: CYCLONEDDS_URI if set, else akf-ilcd's\n"
    "                     shipped dds/loopback.xml; '' for Cyclone's defaults)\n"
    "  --machine ID       the daemon's machine_id; default: the only daemon whose state is\n"
    "                     visible on the domain (an error if there are several)\n"
    "  --timeout S        for finding the daemon, matching and the reply in all (default 5 s);\n"
    "                     the command is sent once more, with the same request id, at half of it\n"
    "  --sender NAME      who sends it, for the daemon's log (default: akf-ilc-ctl USER@HOST)\n"
    "  --verbose          the request id and the timings on stderr\n"
    "  --help             this text\n"
    "  --version          the version and the git revision it was built from\n"
    "Exit status: 0 accepted; 1 rejected (the reason is printed); 2 bad command line, DDS\n"
    "configuration refused, or several daemons and no --machine; 3 no daemon found or no reply\n"
    "within the timeout.\n";

const akfilc::apps::Cli kCli("akf-ilc-ctl", kUsage);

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

struct CtlOptions : akfilc::apps::DdsTarget {
  std::string sender;
  double timeout = 5.0;
  bool verbose = false;
  std::string name;  ///< the command as given
  dds::CommandRequest req;
};

/// COMMAND [N] after the options.
void parse_command(int argc, char** argv, int next, CtlOptions& o) {
  if (next >= argc) kCli.usage_error("expected a command");
  o.name = argv[next++];
  if (!dds::command_from_string(o.name, o.req.kind))
    kCli.usage_error("unknown command '" + o.name + "'");
  if (o.req.kind == akfilc_dds_START) {
    if (next >= argc) kCli.usage_error("start: expected the number of trials");
    const char* n = argv[next++];
    long v = 0;
    if (!akfilc::apps::parse_whole(n, v) || v < 1 || v > 100000000)
      kCli.usage_error(std::string("start: expected a number of trials in 1..100000000, got '") +
                       n + "'");
    o.req.trials = v;
  }
  if (next < argc) kCli.usage_error(std::string("unexpected argument '") + argv[next] + "'");
}

CtlOptions parse_cli(int argc, char** argv) {
  enum : int { kTimeout = 1000, kSender, kVerbose };
  CtlOptions o;
  const auto on_option = [&](int c, const char* arg) {
    switch (c) {
      case kTimeout:
        if (!akfilc::apps::parse_number(arg, o.timeout) || !(o.timeout > 0 && o.timeout <= 3600))
          kCli.usage_error(std::string("--timeout: expected seconds in (0, 3600], got '") + arg +
                           "'");
        break;
      case kSender:
        o.sender = arg;
        break;
      case kVerbose:
        o.verbose = true;
        break;
    }
  };
  // "+": options end at the command, so that nothing after it is taken for one.
  const int first = kCli.dds_options(
      argc, argv, o,
      {{"timeout", kTimeout}, {"sender", kSender}, {"verbose", kVerbose, no_argument}}, on_option,
      "+");
  parse_command(argc, argv, first, o);
  o.req.sender = o.sender.empty() ? default_sender() : o.sender;
  return o;
}

/// Where the daemon was looked for, for the messages.
std::string where(const CtlOptions& o) {
  return "domain " + std::to_string(o.domain) +
         (o.dds_config.empty() ? "" : " (" + o.dds_config + ")");
}

/// The daemon to command, or the exit status (2 several and none named, 3 none found).
std::variant<dds::DaemonInfo, int> find_target(dds::CommandClient& client, const CtlOptions& o,
                                               double left) {
  if (o.machine.empty()) {
    // The machine is found rather than assumed: with one daemon on the domain (the usual case
    // on a controller) nothing needs naming, and with several none is guessed.
    const auto seen = client.discover(o.timeout, 0.3);
    if (seen.empty()) {
      std::cerr << "akf-ilc-ctl: no akf-ilcd's state seen on " << where(o) << " within "
                << seconds_text(o.timeout)
                << ": is it running, with dds.enabled, the same domain and DDS configuration?\n";
      return 3;
    }
    if (seen.size() > 1) {
      std::cerr << "akf-ilc-ctl: several daemons on " << where(o) << ":";
      for (const auto& d : seen)
        std::cerr << " " << d.machine_id << " (" << dds::to_string(d.state) << ")";
      std::cerr << "; name one with --machine\n";
      return 2;
    }
    return seen.front();
  }
  if (const auto found = client.find(o.machine, left)) return *found;
  const auto seen = client.discover(0.0, 0.0);
  std::cerr << "akf-ilc-ctl: no akf-ilcd with machine id '" << o.machine << "' seen on " << where(o)
            << " within " << seconds_text(o.timeout);
  if (!seen.empty()) {
    std::cerr << " (seen:";
    for (const auto& d : seen) std::cerr << " " << d.machine_id;
    std::cerr << ")";
  }
  std::cerr << "\n";
  return 3;
}

/// The outcome on stdout (accepted) or stderr; the exit status.
int report(const CtlOptions& o, const dds::DaemonInfo& target, const dds::CommandOutcome& r) {
  if (o.verbose) {
    std::fprintf(stderr,
                 "akf-ilc-ctl: request id %s, endpoints matched after %.1f ms, written %d "
                 "time(s), reply after %.1f ms\n",
                 r.request_id.c_str(), r.match_s * 1e3, r.writes, r.reply_s * 1e3);
  }
  const std::string cmd =
      o.name + (o.req.kind == akfilc_dds_START ? " " + std::to_string(o.req.trials) : "");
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
                << where(o) << " within " << seconds_text(o.timeout) << "\n";
      return 3;
    case dds::CommandOutcome::Status::no_reply:
      std::cerr << "akf-ilc-ctl: no reply from " << target.machine_id << " to " << cmd << " within "
                << seconds_text(o.timeout) << " (sent " << r.writes << " time(s), request id "
                << r.request_id << "): it may or may not have been applied; see akf-ilc-monitor\n";
      return 3;
  }
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  CtlOptions opts = parse_cli(argc, argv);
  try {
    dds::Participant participant(opts.domain, opts.dds_config);
    dds::CommandClient client(participant.get());
    const auto t0 = std::chrono::steady_clock::now();
    const auto left = [&] {
      const double spent =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return std::max(opts.timeout - spent, 0.0);
    };
    const auto target = find_target(client, opts, left());
    if (const int* rc = std::get_if<int>(&target)) return *rc;
    const auto& daemon = std::get<dds::DaemonInfo>(target);
    opts.req.machine_id = daemon.machine_id;
    return report(opts, daemon, client.send(opts.req, &daemon, left()));
  } catch (const dds::DdsError& e) {
    std::cerr << "akf-ilc-ctl: " << e.what() << "\n";
    return 2;
  }
}
