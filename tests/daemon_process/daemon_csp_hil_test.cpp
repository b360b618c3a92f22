// Over a real SocketCAN vcan0 (label hil, inside tools/vcan-vm): akf-ilcd with config/vcan.yaml's
// axes in cyclic synchronous position mode against akf-ilc-drive-sim on the csp-servo scenario,
// whose plants are the drives' closed position loops. The bring-up from power-on configures the
// PDOs by SDO, checks identity and EDS and selects mode 8; before each trial the drives home by
// method in homing mode 6; 20 trials converge as akf-ilc-sim's on the same scenario; candump's
// log decodes as the standard CiA 402 objects of the modes.
#include <filesystem>
#include <map>
#include <signal.h>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "hil_checks.hpp"
#include "process_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;
using test::Process;
namespace co = can::canopen;

namespace {

const char* kInterface = "vcan0";
constexpr int kTrials = 20;

// config/vcan.yaml with its axes in csp and the csp-servo scenario's nominal models and limits.
std::string csp_daemon_config(const std::string& dir) {
  return test::derived_config(
      dir, "vcan-csp.yaml", "config/vcan.yaml",
      {{"state_dir: out/state-vcan", "state_dir: " + dir + "/state"},
       {"trials: 50", "trials: " + std::to_string(kTrials)},
       {"    mode: raw                      # the paper's plant takes the drive command 0x2000 "
        "(not "
        "csp)\n",
        "    mode: csp\n    homing: {method: 19, speed: 0.5}\n"},
       {"    mode: raw\n", "    mode: csp\n    homing: {method: 19, speed: 0.5}\n"},
       {"    command_step: 1.0e-5           # command units per count, = drive-sim.yaml\n", ""},
       {"    command_step: 1.0e-5\n", ""},
       {"u_max: 1000                    # |u| clamp (command units)", "u_max: 0.5"},
       {"    u_max: 1000\n", "    u_max: 0.5\n"},
       {"numerator: [0.000691]        # Gx(z) = 0.000691 / (z - 0.9324)", "numerator: [0.2]"},
       {"denominator: [1, -0.9324]", "denominator: [1, -0.8]"},
       {"numerator: [0.000980]        # Gy(z) = 0.000980 / (z - 0.9608)", "numerator: [0.25]"},
       {"denominator: [1, -0.9608]", "denominator: [1, -0.75]"},
       {"  enabled: true\n", "  enabled: false\n"},
       {"cpu: -1 ", "cpu: 0 "}});
}

std::string csp_drive_config(const std::string& dir) {
  return test::derived_config(
      dir, "drive-sim-csp.yaml", "config/drive-sim.yaml",
      {{"scenario: scenarios/paper.yaml",
        "scenario: " + test::source_path("config/scenarios/csp-servo.yaml")}});
}

}  // namespace

TEST(CspOverVcan, BringUpHomingByMethodAndTwentyTrialsConvergeAsTheOfflineRun) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil-csp");
  const std::string cfg = csp_daemon_config(dir);
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string dump = std::string(AKFILC_ARTIFACT_DIR) + "/candump-csp-hil.log";

  Process candump(test::candump_command(kInterface), dump, dir + "/candump.err");
  ASSERT_TRUE(candump.started());
  // Powered on before the daemon: the bring-up starts from the drives' power-on dictionary.
  Process sim({"chrt", "-f", "79", "taskset", "-c", "0", AKFILC_DRIVE_SIM_PATH,
               csp_drive_config(dir), "--interface", kInterface},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(sim.running()) << sim.out();
  Process d({AKFILC_DAEMON_PATH, cfg}, dir + "/akf-ilcd.out", dir + "/akf-ilcd.log");
  const auto st = d.wait(240.0);
  const std::string log = d.err();
  sim.signal(SIGTERM);
  sim.wait(10.0);
  EXPECT_TRUE(test::candump_caught_up(dump, kInterface)) << "candump never logged its sentinel";
  candump.signal(SIGINT);
  candump.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;

  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTrials)) << log;
  Scenario s = load_scenario(test::source_path("config/scenarios/csp-servo.yaml"));
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto c = test::compare_with_offline(lines, offline, j, 5);
    ASSERT_GT(c.trials, 0) << "axis " << j;
    std::printf("axis %zu: mean MAE of the last 5 trials over vcan %.3e, offline %.3e (%.3f)\n", j,
                c.daemon, c.offline, c.daemon / c.offline);
    EXPECT_LT(c.daemon, 1.2 * c.offline) << "axis " << j;
    EXPECT_LT(c.daemon, 0.05 * lines.front().mae[j]) << "axis " << j << ": learned";
  }

  // The candump log: every frame a CANopen message; per node the csp objects written by SDO and
  // read back, and target positions in RPDO1 about the reference (metres in micrometre counts).
  const test::CandumpLog dumped = test::read_candump(dump);
  ASSERT_TRUE(dumped.unparsable.empty()) << dumped.unparsable[0];
  std::map<unsigned, std::uint32_t> mapped, mode, display, method;
  std::map<unsigned, int> to_homing, to_csp, edges;
  std::int32_t highest = 0;
  std::size_t rpdo = 0;
  for (const can::Frame& f : dumped.frames) {
    const co::DecodeResult r = co::decode(f);
    ASSERT_TRUE(r.ok()) << can::to_string(f) << ": " << to_string(r.reason());
    if (const auto* sdo = r.get<co::Sdo>()) {
      const bool write = sdo->to_server && sdo->command == co::SdoCommand::download_request;
      if (write && sdo->index == 0x1600 && sdo->subindex == 2) mapped[sdo->node] = sdo_value(*sdo);
      if (write && sdo->index == 0x6060) mode[sdo->node] = sdo_value(*sdo);
      if (write && sdo->index == 0x6060) ++(sdo_value(*sdo) == 6 ? to_homing : to_csp)[sdo->node];
      if (write && sdo->index == 0x6098) method[sdo->node] = sdo_value(*sdo);
      if (!sdo->to_server && sdo->command == co::SdoCommand::upload_response &&
          sdo->index == 0x6061)
        display[sdo->node] = sdo_value(*sdo);
    } else if (const auto* p = r.get<co::Rpdo1>()) {
      ++rpdo;
      highest = std::max(highest, p->command);
      if (p->controlword == 0x1F) ++edges[p->node.value()];
    }
  }
  for (unsigned node : {1U, 2U}) {
    EXPECT_EQ(mapped[node], 0x607A0020U) << "node " << node << ": RPDO1 maps the target position";
    EXPECT_EQ(mode[node], 8U) << "node " << node << ": 0x6060 cyclic synchronous position";
    EXPECT_EQ(display[node], 8U) << "node " << node << ": 0x6061 read back";
    EXPECT_EQ(method[node], 19U) << "node " << node << ": 0x6098, the homing method";
    EXPECT_EQ(to_homing[node], kTrials) << "node " << node << ": homing mode before each trial";
    EXPECT_EQ(to_csp[node], kTrials + 1) << "node " << node << ": csp at bring-up and after";
    EXPECT_GE(edges[node], kTrials) << "node " << node << ": the start edge of each homing";
  }
  EXPECT_GE(rpdo + dumped.dropped, 2U * kTrials * 201U);
  EXPECT_GT(highest, 50000) << "set-points of several cm";
  EXPECT_LT(highest, 500000) << "within u_max";
}
