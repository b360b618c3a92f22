#include "options.hpp"

#include <cctype>
#include <iostream>

namespace akfilc::apps::monitor {

namespace dds = akfilc::dds;

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-monitor [--domain N] [--dds-config FILE] [--machine ID] [--json | --plain]\n"
    "                       [--plot FILE] [--duration S] [--count N] [--until-state STATE]\n"
    "  --domain N          DDS domain id (default 0; akf-ilcd's dds.domain_id)\n"
    "  --dds-config FILE   Cyclone DDS XML configuration (default: CYCLONEDDS_URI if set, else\n"
    "                      akf-ilcd's shipped dds/loopback.xml; '' for Cyclone's defaults)\n"
    "  --machine ID        only this machine (default: every machine on the domain)\n"
    "  --json              one JSON object per received sample and line: the IDL's fields plus\n"
    "                      \"topic\" and \"received_ns\" (CLOCK_REALTIME at receipt)\n"
    "  --plain             one line per sample even on a terminal (the default elsewhere)\n"
    "  --plot FILE         at exit, write the convergence chart (MAE per trial, log scale) as SVG\n"
    "  --duration S        exit after S seconds\n"
    "  --count N           exit after N trial statuses (one per machine, axis and trial)\n"
    "  --until-state STATE exit when a machine reports STATE (e.g. Finished, Paused, Stopped)\n"
    "  --help              this text\n"
    "  --version           the version and the git revision it was built from\n"
    "Exit status: 0 done or ended by SIGINT/SIGTERM; 1 --duration ran out before --count or\n"
    "--until-state was met, or a runtime error; 2 bad command line or DDS configuration.\n";

const Cli kCli("akf-ilc-monitor", kUsage);

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

constexpr akfilc_dds_Lifecycle kStates[] = {
    akfilc_dds_INIT,    akfilc_dds_CONNECTING, akfilc_dds_IDLE,     akfilc_dds_HOMING,
    akfilc_dds_RUNNING, akfilc_dds_LEARNING,   akfilc_dds_FINISHED, akfilc_dds_FAULT,
    akfilc_dds_STOPPED, akfilc_dds_PAUSED};

std::optional<akfilc_dds_Lifecycle> state_from_string(const std::string& s) {
  for (const auto st : kStates) {
    if (lower(dds::to_string(st)) == lower(s)) return st;
  }
  return std::nullopt;
}

// -- what the live view shows, copied out of the DDS samples --

/// --until-state's argument, or a usage error that lists the states.
akfilc_dds_Lifecycle until_state(const char* arg) {
  if (const auto s = state_from_string(arg)) return *s;
  std::string names;
  for (const auto s : kStates) names += std::string(names.empty() ? "" : ", ") + dds::to_string(s);
  kCli.usage_error(std::string("--until-state: unknown state '") + arg + "' (one of " + names +
                   ")");
}

}  // namespace

Options parse(int argc, char** argv) {
  enum : int { kJson = 1000, kPlain, kPlot, kDuration, kCount, kUntil };
  Options o;
  const auto on_option = [&](int c, const char* arg) {
    switch (c) {
      case kJson:
        o.json = true;
        break;
      case kPlain:
        o.plain = true;
        break;
      case kPlot:
        o.plot = arg;
        break;
      case kDuration:
        if (!parse_number(arg, o.duration) || !(o.duration > 0 && o.duration < 1e9))
          kCli.usage_error(std::string("--duration: expected seconds > 0, got '") + arg + "'");
        break;
      case kCount:
        if (!parse_whole(arg, o.count) || o.count <= 0)
          kCli.usage_error(std::string("--count: expected a whole number > 0, got '") + arg + "'");
        break;
      case kUntil:
        o.until_state = until_state(arg);
        break;
    }
  };
  const int first = kCli.dds_options(argc, argv, o,
                                     {{"json", kJson, no_argument},
                                      {"plain", kPlain, no_argument},
                                      {"plot", kPlot},
                                      {"duration", kDuration},
                                      {"count", kCount},
                                      {"until-state", kUntil}},
                                     on_option);
  if (first < argc) kCli.usage_error(std::string("unexpected argument '") + argv[first] + "'");
  if (o.json && o.plain) kCli.usage_error("--json and --plain exclude each other");
  return o;
}

}  // namespace akfilc::apps::monitor
