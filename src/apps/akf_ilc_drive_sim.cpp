// akf-ilc-drive-sim: simulated CANopen axis drives emulating the paper's plant (one node per
// axis), on a SocketCAN interface. See include/akfilc/simulation/drive_sim.hpp for the protocol.
//
//   akf-ilc-drive-sim [CONFIG.yaml] [--interface IF] [--seed S] [--first-trial I]
//                     [--drop F] [--delay N] [--heartbeat-stop-after S] [--heartbeat-stop-at I,K]
//                     [--silent-after S]
//                     [--emcy-trial I] [--emcy-sample K] [--emcy-code C]
//                     [--glitch-trial I] [--glitch-sample K] [--glitch-value V]
//                     [--glitch I,K,V[,NODE]]... [--glitch-jump I,K,D[,NODE]]... [--lose I,K,N]...
//                     [--sdo-fault KIND,NODE,INDEX,SUB[,VALUE]]... [--check-config]
//
// --glitch sends V counts instead of the position at trial I, sample K; --glitch-jump the position
// plus D counts (an impossible jump, no encoder extreme); --lose sends no TPDO1 (of any node) for
// N SYNCs from sample K of trial I; --sdo-fault makes node NODE (0: every node) answer SDO for
// INDEX:SUB with KIND no-answer, abort (VALUE: the abort code) or wrong-value (reads report
// VALUE). Each may be given several times.
//
// Exit status: 0 stopped by SIGTERM/SIGINT (or --check-config passed), 2 bad configuration or
// command line, 1 the bus could not be opened.

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "config_exit.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/reference/reference.hpp>
#include <akfilc/simulation/drive_sim.hpp>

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
    "         [--heartbeat-stop-at TRIAL,SAMPLE]\n"
    "         [--silent-after SECONDS] [--emcy-trial I] [--emcy-sample K] [--emcy-code C]\n"
    "         [--glitch-trial I] [--glitch-sample K] [--glitch-value V]\n"
    "         [--glitch I,K,V[,NODE]]... [--glitch-jump I,K,D[,NODE]]... [--lose I,K,N]...\n"
    "         [--sdo-fault no-answer|abort|wrong-value,NODE,INDEX,SUB[,VALUE]]...\n"
    "         [--check-config]\n"
    "Simulated CANopen CiA 402 drives, one node per axis, emulating the paper's plant on a\n"
    "SocketCAN interface (vcan0), for akf-ilcd with bus.backend: can. CONFIG.yaml defaults to\n"
    "the installed drive-sim.yaml; each option overrides its key.\n"
    "  --interface IF               the SocketCAN interface (interface)\n"
    "  --seed S                     noise seed of the plants (seed; default: the scenario's)\n"
    "  --first-trial I              the trial index of the first homing (first_trial)\n"
    "  --drop FRACTION              drop this fraction of the frames the drives send, [0, 1)\n"
    "  --delay SYNCS                send TPDO1 this many SYNC periods late\n"
    "  --heartbeat-stop-after SECONDS  stop the heartbeat after this long (0: never)\n"
    "  --heartbeat-stop-at I,K      stop the heartbeat from sample K of trial I on\n"
    "  --silent-after SECONDS       send nothing at all after this long (0: never)\n"
    "  --emcy-trial I               send an EMCY and fault in trial I (-1: never)\n"
    "  --emcy-sample K              ... at sample K\n"
    "  --emcy-code C                ... with error code C (e.g. 0x7305)\n"
    "  --glitch-trial I             send one impossible position in trial I (-1: never)\n"
    "  --glitch-sample K            ... at sample K\n"
    "  --glitch-value V             ... of V counts\n"
    "  --glitch I,K,V[,NODE]        V counts instead of the position at trial I, sample K\n"
    "                               (every node, or NODE); may be repeated\n"
    "  --glitch-jump I,K,D[,NODE]   the position plus D counts there; may be repeated\n"
    "  --lose I,K,N                 no TPDO1 of any node for N SYNCs from sample K of trial I;\n"
    "                               may be repeated\n"
    "  --sdo-fault KIND,NODE,INDEX,SUB[,VALUE]  the object dictionary of NODE: no answer, an\n"
    "                               abort, or VALUE read back at INDEX:SUB; may be repeated\n"
    "  --check-config               validate the configuration and exit (0 valid, 2 not)\n"
    "  --help                       this text\n"
    "  --version                    the version and the git revision it was built from\n"
    "Exit status: 0 stopped by SIGTERM/SIGINT (or --check-config passed); 1 the bus could not\n"
    "be opened; 2 bad configuration or command line.\n";

const akfilc::apps::Cli kCli("akf-ilc-drive-sim", kUsage);

/// "a,b,c[,d]": `min_fields`..`ranges.size()` whole numbers, each in its range.
std::vector<long> wholes(const std::string& s, const char* what, std::size_t min_fields,
                         const std::vector<std::pair<long, long>>& ranges) {
  std::vector<long> out;
  std::size_t from = 0;
  while (true) {
    const std::size_t comma = s.find(',', from);
    const std::string part = s.substr(from, comma == std::string::npos ? comma : comma - from);
    if (out.size() >= ranges.size())
      kCli.usage_error(std::string(what) + ": too many fields in '" + s + "'");
    out.push_back(
        kCli.whole(part.c_str(), what, ranges[out.size()].first, ranges[out.size()].second, 0));
    if (comma == std::string::npos) break;
    from = comma + 1;
  }
  if (out.size() < min_fields)
    kCli.usage_error(std::string(what) + ": too few fields in '" + s + "'");
  return out;
}

enum : int {
  kInterface = 1000,
  kSeed,
  kFirstTrial,
  kDrop,
  kDelay,
  kHbStop,
  kHbStopAt,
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
  kSdoFault,
  kCheck
};

struct CommandLine {
  std::string path;
  bool check_only = false;
  // Flags are applied after the file, so they are collected first.
  std::vector<std::pair<int, std::string>> flags;
};

CommandLine parse_cli(int argc, char** argv) {
  using akfilc::apps::Option;
  const auto own = {Option{"interface", kInterface},
                    Option{"seed", kSeed},
                    Option{"first-trial", kFirstTrial},
                    Option{"drop", kDrop},
                    Option{"delay", kDelay},
                    Option{"heartbeat-stop-after", kHbStop},
                    Option{"heartbeat-stop-at", kHbStopAt},
                    Option{"silent-after", kSilent},
                    Option{"emcy-trial", kEmcyTrial},
                    Option{"emcy-sample", kEmcySample},
                    Option{"emcy-code", kEmcyCode},
                    Option{"glitch-trial", kGlitchTrial},
                    Option{"glitch-sample", kGlitchSample},
                    Option{"glitch-value", kGlitchValue},
                    Option{"glitch", kGlitch},
                    Option{"glitch-jump", kGlitchJump},
                    Option{"lose", kLose},
                    Option{"sdo-fault", kSdoFault},
                    Option{"check-config", kCheck, no_argument}};
  CommandLine cl;
  const int first = kCli.options(argc, argv, own, [&](int c, const char* arg) {
    if (c == kCheck) {
      cl.check_only = true;
    } else {
      cl.flags.emplace_back(c, arg);
    }
  });
  if (argc - first > 1) kCli.usage_error("expected at most one configuration file");
  cl.path = first < argc ? argv[first] : AKFILC_DEFAULT_DRIVE_SIM_CONFIG;
  return cl;
}

/// --glitch I,K,V[,NODE] and --glitch-jump I,K,D[,NODE].
void add_glitch(akfilc::drive::DriveFaults& f, const std::string& value, bool jump) {
  const char* what = jump ? "--glitch-jump" : "--glitch";
  const auto w =
      wholes(value, what, 3, {{0, 1000000}, {0, 10000000}, {-2147483648L, 2147483647L}, {1, 127}});
  akfilc::drive::DriveFaults::Glitch g;
  g.trial = static_cast<int>(w[0]);
  g.sample = static_cast<int>(w[1]);
  g.value = static_cast<std::int32_t>(w[2]);
  g.node = w.size() > 3 ? static_cast<unsigned>(w[3]) : 0U;
  g.jump = jump;
  f.glitches.push_back(g);
}

/// --sdo-fault KIND,NODE,INDEX,SUB[,VALUE].
void add_sdo_fault(akfilc::drive::DriveFaults& f, const std::string& value) {
  using Kind = akfilc::drive::DriveFaults::Sdo::Kind;
  const std::size_t comma = value.find(',');
  const std::string kind = value.substr(0, comma);
  akfilc::drive::DriveFaults::Sdo d;
  if (kind == "no-answer") {
    d.kind = Kind::no_answer;
  } else if (kind == "abort") {
    d.kind = Kind::abort;
  } else if (kind == "wrong-value") {
    d.kind = Kind::wrong_value;
  } else {
    kCli.usage_error("--sdo-fault: expected no-answer, abort or wrong-value, got '" + kind + "'");
  }
  if (comma == std::string::npos) kCli.usage_error("--sdo-fault: expected KIND,NODE,INDEX,SUB");
  const auto w = wholes(value.substr(comma + 1), "--sdo-fault", 3,
                        {{0, 127}, {0, 0xFFFF}, {0, 0xFF}, {0, 0xFFFFFFFFL}});
  d.node = static_cast<unsigned>(w[0]);
  d.index = static_cast<std::uint16_t>(w[1]);
  d.subindex = static_cast<std::uint8_t>(w[2]);
  d.value =
      w.size() > 3 ? static_cast<std::uint32_t>(w[3]) : (d.kind == Kind::abort ? 0x08000000U : 0U);
  f.sdo.push_back(d);
}

/// The fault flags (all but --interface, --seed and --first-trial).
void apply_fault(akfilc::drive::DriveFaults& f, int flag, const std::string& value) {
  const char* v = value.c_str();
  switch (flag) {
    case kDrop:
      f.drop_fraction = kCli.number(v, "--drop", 0.0, 0.999);
      break;
    case kDelay:
      f.delay_syncs = static_cast<int>(kCli.whole(v, "--delay", 0, 1000, 0));
      break;
    case kHbStop:
      f.heartbeat_stop_after = kCli.number(v, "--heartbeat-stop-after", 0.0, 1e9);
      break;
    case kHbStopAt: {
      const auto w = wholes(value, "--heartbeat-stop-at", 2, {{0, 1000000}, {0, 10000000}});
      f.heartbeat_stop_trial = static_cast<int>(w[0]);
      f.heartbeat_stop_sample = static_cast<int>(w[1]);
      break;
    }
    case kSilent:
      f.silent_after = kCli.number(v, "--silent-after", 0.0, 1e9);
      break;
    case kEmcyTrial:
      f.emcy_trial = static_cast<int>(kCli.whole(v, "--emcy-trial", -1, 1000000, 0));
      break;
    case kEmcySample:
      f.emcy_sample = static_cast<int>(kCli.whole(v, "--emcy-sample", 0, 10000000, 0));
      break;
    case kEmcyCode:
      f.emcy_code = static_cast<std::uint16_t>(kCli.whole(v, "--emcy-code", 0, 0xFFFF, 0));
      break;
    case kGlitchTrial:
      f.glitch_trial = static_cast<int>(kCli.whole(v, "--glitch-trial", -1, 1000000, 0));
      break;
    case kGlitchSample:
      f.glitch_sample = static_cast<int>(kCli.whole(v, "--glitch-sample", 0, 10000000, 0));
      break;
    case kGlitchValue:
      f.glitch_value =
          static_cast<std::int32_t>(kCli.whole(v, "--glitch-value", -2147483648L, 2147483647L, 0));
      break;
    case kGlitch:
    case kGlitchJump:
      add_glitch(f, value, flag == kGlitchJump);
      break;
    case kLose: {
      const auto w = wholes(value, "--lose", 3, {{0, 1000000}, {0, 10000000}, {1, 10000000}});
      f.losses.push_back({static_cast<int>(w[0]), static_cast<int>(w[1]), static_cast<int>(w[2])});
      break;
    }
    case kSdoFault:
      add_sdo_fault(f, value);
      break;
    default:
      break;
  }
}

/// The command line's flags over the file's settings, in their order.
void apply_flags(akfilc::drive::DriveSimFile& file, const CommandLine& cl) {
  auto& cfg = file.config;
  for (const auto& [flag, value] : cl.flags) {
    if (flag == kInterface) {
      file.interface = value;
    } else if (flag == kSeed) {
      cfg.seed = static_cast<std::uint64_t>(
          kCli.whole(value.c_str(), "--seed", 0, 0x7fffffffffffffffL, 0));
    } else if (flag == kFirstTrial) {
      cfg.first_trial = static_cast<int>(kCli.whole(value.c_str(), "--first-trial", 0, 1000000, 0));
    } else {
      apply_fault(cfg.faults, flag, value);
    }
  }
  for (const auto& g : cfg.faults.glitches) {
    bool known = g.node == 0;
    for (const auto& a : cfg.axes) known = known || a.node == g.node;
    if (!known) kCli.usage_error("--glitch: no axis has node " + std::to_string(g.node));
  }
}

/// Until SIGTERM/SIGINT; the exit status.
int run_drives(const akfilc::drive::DriveSimFile& file) {
  namespace canopen = akfilc::can::canopen;
  const auto& cfg = file.config;
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  try {
    akfilc::can::SocketCanOptions opts;
    opts.interface = file.interface;
    // The drives listen to NMT, SYNC, their own RPDO1 and SDO requests only.
    opts.filters.push_back(akfilc::can::Filter::exact(canopen::kNmtId));
    opts.filters.push_back(akfilc::can::Filter::exact(canopen::kSyncId));
    for (const auto& a : cfg.axes) {
      opts.filters.push_back(akfilc::can::Filter::exact(
          canopen::cob_id(canopen::kRpdo1Base, canopen::NodeId(a.node))));
      opts.filters.push_back(akfilc::can::Filter::exact(
          canopen::cob_id(canopen::kSdoRxBase, canopen::NodeId(a.node))));
    }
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

}  // namespace

int main(int argc, char** argv) {
  const CommandLine cl = parse_cli(argc, argv);
  akfilc::drive::DriveSimFile file = akfilc::apps::load_or_exit(
      "akf-ilc-drive-sim", [&] { return akfilc::drive::load_drive_sim_config(cl.path); });
  apply_flags(file, cl);
  if (cl.check_only) {
    std::cout << cl.path << ": OK (" << file.config.axes.size() << " axes on "
              << file.interface << ")\n";
    return 0;
  }
  return run_drives(file);
}
