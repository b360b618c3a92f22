// The real akf-ilcd (label daemon) homing Y by a CiA 402 method on the in-process simulated drives
// (X by the edge): a homing error and a homing that never attains each stop it with exit status 3
// and one log line an operator can act on, after the trials before it were run and learned.
#include <string>

#include <gtest/gtest.h>

#include "process_harness.hpp"

using namespace akfilc;
using test::Process;

namespace {

// config/default.yaml, short, with Y homed by method 37 and a homing fault before trial 1.
std::string config(const std::string& dir, const std::string& homing, const std::string& fault) {
  return test::fast_default_config(
      dir, dir + "/state", 3,
      {{"    # x0: from the scenario (0.02); if given it must equal it",
        "    homing: " + homing + "\n    # x0: from the scenario (0.02)"},
       {"    glitch: {trial: -1, sample: 50, node: 1, value: 2147483647}  # one impossible "
        "position",
        "    glitch: {trial: -1, sample: 50, node: 1, value: 2147483647}\n    homing: " + fault}});
}

std::string run(const std::string& cfg, const std::string& dir, int& code) {
  Process d({AKFILC_DAEMON_PATH, cfg}, dir + "/out", dir + "/err");
  const auto st = d.wait(120.0);
  code = st.exited ? st.code : -1;
  return d.err();
}

}  // namespace

TEST(DaemonHoming, AHomingErrorExitsThreeNamingTheAxisAndTheStatusword) {
  const std::string dir = test::fresh_dir("homing-error");
  int code = 0;
  const std::string log =
      run(config(dir, "{method: 37}", "{kind: error, node: 2, trial: 1}"), dir, code);
  EXPECT_EQ(code, 3) << log;
  EXPECT_NE(log.find("FAULT before trial 1: homing error on axis Y (statusword 0x"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("bit 13 in homing mode); drives quick-stopped and disabled"),
            std::string::npos)
      << log;
  EXPECT_EQ(test::trial_lines(log).size(), 1U) << "trial 0 ran and was learned\n" << log;
}

TEST(DaemonHoming, AHomingThatNeverAttainsTimesOutAfterItsTimeout) {
  const std::string dir = test::fresh_dir("homing-stall");
  int code = 0;
  const std::string log =
      run(config(dir, "{method: 37, timeout: 0.5}", "{kind: stall, node: 2, trial: 2}"), dir, code);
  EXPECT_EQ(code, 3) << log;
  EXPECT_NE(log.find("FAULT before trial 2: homing timeout on axis Y: not attained within 0.5 s "
                     "(axes[].homing.timeout); drives quick-stopped and disabled"),
            std::string::npos)
      << log;
  EXPECT_EQ(test::trial_lines(log).size(), 2U) << log;
}
