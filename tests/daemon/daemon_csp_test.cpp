// The daemon in-process in cyclic synchronous position mode (axes[].mode: csp) on the csp-servo
// scenario, whose plants are the drives' closed position loops: the bring-up writes the CiA 402
// objects of the mode, every RPDO1 carries the learned set-point as target position counts, and
// the learning converges as akf-ilc-sim's on the same scenario.
#include <map>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;
namespace co = can::canopen;

namespace {

const std::string kScenario = std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/csp-servo.yaml";

// `axis`: more keys of both axes; `bus`: more keys of the bus section.
daemon::DaemonConfig csp_config(const std::string& dir, int trials, const std::string& axis = "",
                                const std::string& bus = "") {
  const std::string keys = "mode: csp, position_step: 1.0e-6, u_max: 0.5" + axis;
  auto c = test::written_config(
      dir, "csp.yaml",
      "machine_id: csp\naxes:\n  - {name: X, node: 1, " + keys + "}\n  - {name: Y, node: 2, " +
          keys + "}\nbus: {backend: simulated, scenario: " + kScenario + bus + "}\n",
      trials);
  c.trial.period = 0.001;
  return c;
}

}  // namespace

TEST(DaemonCsp, CommissionsTheModeAndConvergesAsTheOfflineRun) {
  const auto cfg = csp_config(test::fresh_dir("d_csp"), 30);
  ASSERT_EQ(cfg.axes[0].mode, daemon::DriveMode::csp);
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  ASSERT_EQ(reports.size(), 30U) << daemon::to_string(h.ctl().fault_reason());

  // What went on the bus: per node the mode and the RPDO1 mapping of the target position, and
  // target positions that follow the learned set-point (about the reference, in metres).
  std::map<unsigned, std::uint32_t> mapping, mode;
  std::int32_t lowest = 0, highest = 0;
  for (const can::Frame& f : h.frames()) {
    const co::DecodeResult r = co::decode(f);
    if (const auto* s = r.get<co::Sdo>()) {
      if (!s->to_server || s->command != co::SdoCommand::download_request) continue;
      if (s->index == 0x1600 && s->subindex == 2) mapping[s->node] = co::sdo_value(*s);
      if (s->index == 0x6060) mode[s->node] = co::sdo_value(*s);
    } else if (const auto* p = r.get<co::Rpdo1>()) {
      lowest = std::min(lowest, p->command);
      highest = std::max(highest, p->command);
    }
  }
  for (unsigned node : {1U, 2U}) {
    EXPECT_EQ(mapping[node], 0x607A0020U) << "node " << node << ": 0x1600:02";
    EXPECT_EQ(mode[node], 8U) << "node " << node << ": 0x6060, cyclic synchronous position";
  }
  EXPECT_GT(highest, 50000) << "a set-point of some 5 cm or more in micrometre counts";
  EXPECT_LT(highest, 500000) << "within u_max";

  Scenario s = load_scenario(kScenario);
  s.trials = 30;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const double daemon_mae = test::mean_mae(reports, j, 20);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 20);
    std::printf("axis %zu: mean MAE of trials 20-29 %.3e, akf-ilc-sim %.3e (ratio %.3f)\n", j,
                daemon_mae, offline_mae, daemon_mae / offline_mae);
    EXPECT_LT(daemon_mae, 1.2 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.2) << "axis " << j;
  }
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
}

// Homing by method before every trial (homing mode 6, a move to the switch at x0): the drives
// home as often as trials run, and the learning converges as it does with the edge.
TEST(DaemonCsp, HomingByAMethodBeforeEveryTrialConvergesAsTheOfflineRun) {
  const auto cfg =
      csp_config(test::fresh_dir("d_csp_home"), 20, ", homing: {method: 19, speed: 0.5}");
  ASSERT_EQ(cfg.axes[1].homing.kind, drive::HomingConfig::Kind::method);
  ASSERT_EQ(cfg.axes[1].homing.speed, 500000U) << "0.5 m/s in micrometre counts";
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  ASSERT_EQ(reports.size(), 20U) << daemon::to_string(h.ctl().fault_reason());
  std::map<unsigned, int> to_homing, method;
  for (const can::Frame& f : h.frames()) {
    const co::DecodeResult r = co::decode(f);
    const auto* s = r.get<co::Sdo>();
    if (s == nullptr || !s->to_server || s->command != co::SdoCommand::download_request) continue;
    if (s->index == 0x6060 && co::sdo_value(*s) == 6) ++to_homing[s->node];
    if (s->index == 0x6098) method[s->node] = static_cast<int>(co::sdo_value(*s));
  }
  for (unsigned node : {1U, 2U}) {
    EXPECT_EQ(to_homing[node], 20) << "node " << node << ": homing mode once a trial";
    EXPECT_EQ(method[node], 19) << "node " << node << ": 0x6098";
  }
  Scenario s = load_scenario(kScenario);
  s.trials = 20;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const double daemon_mae = test::mean_mae(reports, j, 15);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 15);
    EXPECT_LT(daemon_mae, 1.2 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.2) << "axis " << j;
  }
}

// A drive that reports a homing error (statusword bit 13) before trial 3: Fault, naming the
// reason and the axis; trials 0-2 were run and learned, trial 3 never started.
TEST(DaemonCsp, AHomingErrorIsAFaultBeforeTheTrialStarts) {
  const auto cfg = csp_config(test::fresh_dir("d_csp_home_err"), 10, ", homing: {method: 37}",
                              ", faults: {homing: {kind: error, node: 2, trial: 3}}");
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  EXPECT_EQ(h.ctl().fault_reason(), daemon::FaultReason::homing_error)
      << daemon::to_string(h.ctl().fault_reason());
  ASSERT_EQ(reports.size(), 3U);
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
}
