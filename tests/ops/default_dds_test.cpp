// The operators' tools find the daemon without DDS options (label dds): akf-ilcd on
// config/default.yaml (shortened as every tests/ops daemon; its DDS settings as shipped: domain 0,
// config/dds/loopback.xml), then akf-ilc-monitor and akf-ilc-ctl of the build tree with neither
// --domain, --dds-config nor CYCLONEDDS_URI: they take the same loopback settings and meet it.
// --dds-config and CYCLONEDDS_URI still override the default (a missing file named by either is
// refused, where the default would have worked). Only --machine is given, so that another daemon
// on this host's domain 0 (someone's tools/run) cannot be the one the test talks to.
#include <cstdlib>
#include <optional>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "ops_harness.hpp"

using namespace akfilc;
using namespace akfilc::test;

namespace {

/// Unsets CYCLONEDDS_URI for the processes started in its lifetime (they take environ).
class WithoutCycloneUri {
 public:
  WithoutCycloneUri() {
    if (const char* v = std::getenv("CYCLONEDDS_URI")) saved_ = v;
    ::unsetenv("CYCLONEDDS_URI");
  }
  WithoutCycloneUri(const WithoutCycloneUri&) = delete;
  WithoutCycloneUri& operator=(const WithoutCycloneUri&) = delete;
  ~WithoutCycloneUri() {
    if (saved_) ::setenv("CYCLONEDDS_URI", saved_->c_str(), 1);
  }

 private:
  std::optional<std::string> saved_;
};

}  // namespace

TEST(DefaultDds, MonitorAndCtlMeetTheShippedConfigurationsDaemonWithoutDdsOptions) {
  const std::string dir = fresh_dir("default_dds");
  const std::string machine = "default-dds-" + std::to_string(::getpid());
  const std::string cfg =
      ops_config(dir, 0, 0, {{"machine_id: gantry-sim", "machine_id: " + machine}});
  WithoutCycloneUri no_uri;
  Process d({kDaemon, cfg}, dir + "/daemon.out", dir + "/daemon.err");
  ASSERT_TRUE(d.started());

  const auto mon =
      run_tool({kMonitor, "--json", "--machine", machine, "--count", "1", "--duration", "30"}, dir,
               "monitor", 40.0);
  ASSERT_TRUE(exited_with(mon, 0)) << describe(mon) << "\ndaemon:\n" << d.err();
  const auto statuses = of_topic(json_lines(mon.out), "akfilc/trial_status");
  ASSERT_FALSE(statuses.empty()) << mon.out;
  EXPECT_EQ(statuses.front().value("machine_id", ""), machine);

  const auto pause = run_tool({kCtl, "--machine", machine, "pause"}, dir, "pause");
  EXPECT_TRUE(exited_with(pause, 0)) << describe(pause);
  const auto stop = run_tool({kCtl, "--machine", machine, "stop"}, dir, "stop");
  EXPECT_TRUE(exited_with(stop, 0)) << describe(stop);
  const auto st = d.wait(20.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
  EXPECT_NE(d.err().find("pause"), std::string::npos) << d.err();
}

TEST(DefaultDds, DdsConfigAndCycloneUriStillOverrideTheDefault) {
  const std::string dir = fresh_dir("default_dds_override");
  const std::string missing = dir + "/missing.xml";
  WithoutCycloneUri no_uri;
  const auto by_flag =
      run_tool({kCtl, "--dds-config", missing, "--timeout", "1", "stop"}, dir, "flag");
  EXPECT_TRUE(exited_with(by_flag, 2)) << describe(by_flag);
  EXPECT_NE(by_flag.err.find(missing), std::string::npos) << describe(by_flag);
  ::setenv("CYCLONEDDS_URI", ("file://" + missing).c_str(), 1);
  const auto by_env = run_tool({kMonitor, "--duration", "1"}, dir, "env");
  ::unsetenv("CYCLONEDDS_URI");
  EXPECT_TRUE(exited_with(by_env, 2)) << describe(by_env);
}
