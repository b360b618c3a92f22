// akf-ilc-drive-sim: simulated CANopen axis drives emulating the paper's plant (one node per
// axis), on a SocketCAN interface. See include/akfilc/drive/drive_sim.hpp for the protocol.
//
//   akf-ilc-drive-sim [CONFIG.yaml] [--interface IF] [--seed S] [--first-trial I]
//                     [--drop F] [--delay N] [--heartbeat-stop-after S] [--silent-after S]
//                     [--emcy-trial I] [--emcy-sample K] [--emcy-code C]
//                     [--glitch-trial I] [--glitch-sample K] [--glitch-value V]
//                     [--glitch I,K,V[,NODE]]... [--glitch-jump I,K,D[,NODE]]... [--lose I,K,N]...
//                     [--check-config]
//
// --glitch sends V counts instead of the position at trial I, sample K; --glitch-jump the position
// plus D counts (an impossible jump, no encoder extreme); --lose sends no TPDO1 (of any node) for
// N SYNCs from sample K of trial I. Each may be given several times.
//
// Exit status: 0 stopped by SIGTERM/SIGINT (or --check-config passed), 2 bad configuration or
// command line, 1 the bus could not be opened.

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <getopt.h>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/drive/drive_sim.hpp>
#include <akfilc/reference/reference.hpp>

#ifndef AKFILC_DEFAULT_DRIVE_SIM_CONFIG
#define AKFILC_DEFAULT_DRIVE_SIM_CONFIG "config/drive-sim.yaml"
#endif

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int /*signal*/) {
  g_stop = true;
}

constexpr const char* kUsage =
    "usage: akf-ilc-drive-sim [CONFIG.yaml] [--interface IF] [--seed S] [--first-trial I]\n"
    "         [--drop FRACTION] [--delay SYNCS] [--heartbeat-stop-after SECONDS]\n"
    "         [--silent-after SECONDS] [--emcy-trial I] [--emcy-sample K] [--emcy-code C]\n"
    "         [--glitch-trial I] [--glitch-sample K] [--glitch-value V]\n"
    "         [--glitch I,K,V[,NODE]]... [--glitch-jump I,K,D[,NODE]]... [--lose I,K,N]...\n"
    "         [--check-config]\n";

[[noreturn]] void usage_error(const std::string& what) {
  akfilc::apps::usage_exit("akf-ilc-drive-sim", what, kUsage);
}

double number(const char* s, const char* what, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !(v >= lo && v <= hi)) {
    usage_error(std::string(what) + ": expected a number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + s + "'");
  }
  return v;
}

long whole(const char* s, const char* what, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 0);
  if (end == s || *end != '\0' || v < lo || v > hi) {
    usage_error(std::string(what) + ": expected a whole number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + s + "'");
  }
  return v;
}

/// "a,b,c[,d]": `min_fields`..`ranges.size()` whole numbers, each in its range.
std::vector<long> wholes(const std::string& s, const char* what, std::size_t min_fields,
                         const std::vector<std::pair<long, long>>& ranges) {
  std::vector<long> out;
  std::size_t from = 0;
  while (true) {
    const std::size_t comma = s.find(',', from);
    const std::string part = s.substr(from, comma == std::string::npos ? comma : comma - from);
    if (out.size() >= ranges.size())
      usage_error(std::string(what) + ": too many fields in '" + s + "'");
    out.push_back(whole(part.c_str(), what, ranges[out.size()].first, ranges[out.size()].second));
    if (comma == std::string::npos) break;
    from = comma + 1;
  }
  if (out.size() < min_fields) usage_error(std::string(what) + ": too few fields in '" + s + "'");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  enum : int {
    kInterface = 1000,
    kSeed,
    kFirstTrial,
    kDrop,
    kDelay,
    kHbStop,
    kSilent,
    kEmcyTrial,
    kEmcySample,
    kEmcyCode,
    kGlitchTrial,
    kGlitchSample,
    kGlitchValue,
    kGlitch,
    kGlitchJump,
    kLose,
    kCheck,
    kHelp
  };
  static const option options[] = {{"interface", required_argument, nullptr, kInterface},
                                   {"seed", required_argument, nullptr, kSeed},
                                   {"first-trial", required_argument, nullptr, kFirstTrial},
                                   {"drop", required_argument, nullptr, kDrop},
                                   {"delay", required_argument, nullptr, kDelay},
                                   {"heartbeat-stop-after", required_argument, nullptr, kHbStop},
                                   {"silent-after", required_argument, nullptr, kSilent},
                                   {"emcy-trial", required_argument, nullptr, kEmcyTrial},
                                   {"emcy-sample", required_argument, nullptr, kEmcySample},
                                   {"emcy-code", required_argument, nullptr, kEmcyCode},
                                   {"glitch-trial", required_argument, nullptr, kGlitchTrial},
                                   {"glitch-sample", required_argument, nullptr, kGlitchSample},
                                   {"glitch-value", required_argument, nullptr, kGlitchValue},
                                   {"glitch", required_argument, nullptr, kGlitch},
                                   {"glitch-jump", required_argument, nullptr, kGlitchJump},
                                   {"lose", required_argument, nullptr, kLose},
                                   {"check-config", no_argument, nullptr, kCheck},
                                   {"help", no_argument, nullptr, kHelp},
                                   {nullptr, 0, nullptr, 0}};
  // Flags are applied after the file, so collect them first.
  std::vector<std::pair<int, std::string>> flags;
  bool check_only = false;
  opterr = 0;
  int c = 0;
  while ((c = getopt_long(argc, argv, "", options, nullptr)) != -1) {
    if (c == kHelp) {
      std::cout << kUsage;
      return 0;
    }
    if (c == kCheck) {
      check_only = true;
      continue;
    }
    if (c == '?' || c == ':')
      usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    flags.emplace_back(c, optarg);
  }
  if (argc - optind > 1) usage_error("expected at most one configuration file");
  const std::string path = optind < argc ? argv[optind] : AKFILC_DEFAULT_DRIVE_SIM_CONFIG;

  akfilc::drive::DriveSimFile file;
  try {
    file = akfilc::drive::load_drive_sim_config(path);
  } catch (const akfilc::ConfigError& e) {
    std::cerr << "akf-ilc-drive-sim: " << e.what() << "\n";
    return 2;
  } catch (const akfilc::ReferenceError& e) {
    std::cerr << "akf-ilc-drive-sim: " << e.what() << "\n";
    return 2;
  }
  auto& cfg = file.config;
  auto& f = cfg.faults;
  for (const auto& [flag, value] : flags) {
    const char* v = value.c_str();
    switch (flag) {
      case kInterface:
        file.interface = value;
        break;
      case kSeed:
        cfg.seed = static_cast<std::uint64_t>(whole(v, "--seed", 0, 0x7fffffffffffffffL));
        break;
      case kFirstTrial:
        cfg.first_trial = static_cast<int>(whole(v, "--first-trial", 0, 1000000));
        break;
      case kDrop:
        f.drop_fraction = number(v, "--drop", 0.0, 0.999);
        break;
      case kDelay:
        f.delay_syncs = static_cast<int>(whole(v, "--delay", 0, 1000));
        break;
      case kHbStop:
        f.heartbeat_stop_after = number(v, "--heartbeat-stop-after", 0.0, 1e9);
        break;
      case kSilent:
        f.silent_after = number(v, "--silent-after", 0.0, 1e9);
        break;
      case kEmcyTrial:
        f.emcy_trial = static_cast<int>(whole(v, "--emcy-trial", -1, 1000000));
        break;
      case kEmcySample:
        f.emcy_sample = static_cast<int>(whole(v, "--emcy-sample", 0, 10000000));
        break;
      case kEmcyCode:
        f.emcy_code = static_cast<std::uint16_t>(whole(v, "--emcy-code", 0, 0xFFFF));
        break;
      case kGlitchTrial:
        f.glitch_trial = static_cast<int>(whole(v, "--glitch-trial", -1, 1000000));
        break;
      case kGlitchSample:
        f.glitch_sample = static_cast<int>(whole(v, "--glitch-sample", 0, 10000000));
        break;
      case kGlitchValue:
        f.glitch_value =
            static_cast<std::int32_t>(whole(v, "--glitch-value", -2147483648L, 2147483647L));
        break;
      case kGlitch:
      case kGlitchJump: {
        const char* what = flag == kGlitch ? "--glitch" : "--glitch-jump";
        const auto w = wholes(value, what, 3,
                              {{0, 1000000}, {0, 10000000}, {-2147483648L, 2147483647L}, {1, 127}});
        akfilc::drive::DriveFaults::Glitch g;
        g.trial = static_cast<int>(w[0]);
        g.sample = static_cast<int>(w[1]);
        g.value = static_cast<std::int32_t>(w[2]);
        g.node = w.size() > 3 ? static_cast<unsigned>(w[3]) : 0U;
        g.jump = flag == kGlitchJump;
        f.glitches.push_back(g);
        break;
      }
      case kLose: {
        const auto w = wholes(value, "--lose", 3, {{0, 1000000}, {0, 10000000}, {1, 10000000}});
        f.losses.push_back(
            {static_cast<int>(w[0]), static_cast<int>(w[1]), static_cast<int>(w[2])});
        break;
      }
      default:
        break;
    }
  }
  for (const auto& g : f.glitches) {
    bool known = g.node == 0;
    for (const auto& a : cfg.axes) known = known || a.node == g.node;
    if (!known) usage_error("--glitch: no axis has node " + std::to_string(g.node));
  }
  if (check_only) {
    std::cout << path << ": OK (" << cfg.axes.size() << " axes on " << file.interface << ")\n";
    return 0;
  }

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  try {
    akfilc::can::SocketCanOptions opts;
    opts.interface = file.interface;
    // The drives listen to NMT, SYNC and their own RPDO1 only.
    opts.filters.push_back(akfilc::can::Filter::exact(0x000));
    opts.filters.push_back(akfilc::can::Filter::exact(0x080));
    for (const auto& a : cfg.axes)
      opts.filters.push_back(akfilc::can::Filter::exact(0x200 + a.node));
    akfilc::can::SocketCanBus bus(opts);
    akfilc::drive::DriveSimulator sim(cfg);
    std::cerr << "akf-ilc-drive-sim: " << cfg.axes.size() << " axis node(s) on "
              << file.interface << ", seed " << cfg.seed << "\n";
    sim.run(bus, g_stop);
    const auto& s = sim.stats();
    std::cerr << "akf-ilc-drive-sim: stopped after " << s.syncs << " SYNCs, " << s.homings
              << " homings, " << s.frames_sent << " frames sent, " << s.frames_dropped
              << " dropped on purpose, " << s.rejected << " rejected\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-drive-sim: " << e.what() << "\n";
    return 1;
  }
}
