// An unsaved learned state as the operators' tools see it over DDS (issue 15 item 3): the
// daemon's state directory is a symlink to a directory that does not exist yet, so that every
// write fails (on any machine, root or not), with trial.on_persist_failure: pause. The monitor's
// --json shows the machine Paused with learning_unsaved, persist_hold, no state on disk and why,
// and the trial's status with state_saved false; once the directory exists the daemon writes,
// goes on by itself, and the monitor shows the state saved.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ops_harness.hpp"

using namespace akfilc;
using nlohmann::json;
using test::Process;

namespace {

constexpr int kDomain = 121;  // this test's own DDS domain (loopback only)

/// The monitor's --json for `seconds`: the daemon's durable samples arrive at once.
std::vector<json> snapshot(const std::string& dir, const std::string& name, const char* seconds) {
  const auto r =
      test::run_tool(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                                  {"--json", "--duration", seconds}),
                     dir, name);
  EXPECT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  return test::json_lines(r.out);
}

/// The last sample of `topic` (of `axis`, if given) in `lines`; null when there is none.
json last_of(const std::vector<json>& lines, const std::string& topic,
             const std::string& axis = "") {
  json out;
  for (const auto& j : test::of_topic(lines, topic)) {
    if (axis.empty() || j.value("axis", "") == axis) out = j;
  }
  return out;
}

}  // namespace

TEST(OpsPersist, TheMonitorSeesUnsavedLearningAHoldAndTheStateSavedOnceItCanBeWritten) {
  const std::string dir = test::fresh_dir("ops_persist");
  const std::string target = dir + "/not-yet/state";
  test::fs::create_directory_symlink(target, dir + "/state");
  Process d({test::kDaemon,
             test::ops_config(dir, kDomain, 3,
                              {{"on_persist_failure: continue ", "on_persist_failure: pause "}})},
            dir + "/daemon.out", dir + "/daemon.err");
  ASSERT_TRUE(
      test::wait_until([&] { return d.err().find("holding at home") != std::string::npos; }, 30.0))
      << d.err();

  const auto held = snapshot(dir, "held", "1.5");
  const json state = last_of(held, "akfilc/state");
  ASSERT_FALSE(state.is_null()) << d.err();
  EXPECT_EQ(state["state"], "Paused") << state;
  EXPECT_EQ(state["paused"], false) << state;  // no operator's pause: the persistence's hold
  EXPECT_EQ(state["learning_unsaved"], true) << state;
  EXPECT_EQ(state["persist_hold"], true) << state;
  EXPECT_EQ(state["saved_next_trial"], -1) << state;
  EXPECT_GE(state["persist_failures"].get<long>(), 1) << state;
  EXPECT_NE(state["persist_error"].get<std::string>().find("No such file or directory"),
            std::string::npos)
      << state;
  for (const std::string axis : {"X", "Y"}) {
    const json st = last_of(held, "akfilc/trial_status", axis);
    ASSERT_FALSE(st.is_null()) << axis;
    EXPECT_EQ(st["state_saved"], false) << st;
    EXPECT_FALSE(st["persist_error"].get<std::string>().empty()) << st;
  }
  const json loop = last_of(held, "akfilc/loop_stats");
  ASSERT_FALSE(loop.is_null());
  EXPECT_EQ(loop["persist_failures"], state["persist_failures"]) << loop;

  test::fs::create_directories(target);  // the next retry writes; the trials go on by themselves
  ASSERT_TRUE(test::wait_until([&] { return test::trial_lines(d.err()).size() >= 3; }, 30.0))
      << d.err();
  ASSERT_TRUE(test::wait_until(
      [&] {
        const json s = last_of(snapshot(dir, "saved", "1"), "akfilc/state");
        return !s.is_null() && s["learning_unsaved"] == false && s["saved_next_trial"] == 3;
      },
      20.0, 0.2))
      << test::slurp(dir + "/saved.out") << d.err();
  const json saved = last_of(test::json_lines(test::slurp(dir + "/saved.out")), "akfilc/state");
  EXPECT_EQ(saved["persist_hold"], false) << saved;
  EXPECT_EQ(saved["persist_error"], "") << saved;
  EXPECT_EQ(saved["state"], "Finished") << saved;

  d.signal(SIGTERM);
  const auto st = d.wait(15.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
}
