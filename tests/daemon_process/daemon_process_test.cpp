// The real akf-ilcd binary as a separate process (label daemon), on the in-process simulated
// drives of config/default.yaml shortened to N = 50 at 500 Hz: SIGTERM mid-trial and resume, a
// second signal, kill -9 at random moments, --check-config and a refused state file.
// (The Controller itself is tested in-process in tests/daemon/.)
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <random>
#include <signal.h>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "process_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using persistence::LoadStatus;
using test::Process;

namespace {

const std::string kDaemon = AKFILC_DAEMON_PATH;

std::uint64_t hash_of(const std::string& config_path) {
  return daemon::learning_hash(daemon::load_daemon_config(config_path));
}

bool has_trial(const std::string& log, long trial) {
  for (const auto& t : test::trial_lines(log)) {
    if (t.trial >= trial) return true;
  }
  return false;
}

std::string status_name(LoadStatus s) {
  return s == LoadStatus::loaded ? "loaded" : s == LoadStatus::absent ? "absent" : "refused";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST(DaemonProcess, SigtermMidTrialExitsZeroPersistsAndTheRestartResumes) {
  const std::string dir = test::fresh_dir("sigterm");
  const std::string state = dir + "/state";
  const std::string cfg = test::fast_default_config(dir, state, 0);  // until stopped
  const std::uint64_t hash = hash_of(cfg);

  long next = -1;
  {
    Process d({kDaemon, cfg}, dir + "/run1.out", dir + "/run1.err");
    ASSERT_TRUE(d.started());
    ASSERT_TRUE(test::wait_until([&] { return has_trial(d.err(), 2); }, 60.0))
        << "no trial 2 reported:\n"
        << d.err();
    // Trial 2 has just been reported: trial 3 is homing or running now.
    const auto t0 = std::chrono::steady_clock::now();
    d.signal(SIGTERM);
    const auto st = d.wait(5.0);
    const double stop_s = seconds_since(t0);
    const std::string log = d.err();
    ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
    RecordProperty("sigterm_to_exit_ms", std::to_string(static_cast<int>(stop_s * 1e3)));
    EXPECT_NE(log.find("Terminated: stopping after this sample"), std::string::npos) << log;
    EXPECT_NE(log.find("state Stopped"), std::string::npos) << log;
    const auto lines = test::trial_lines(log);
    ASSERT_GE(lines.size(), 3U) << log;
    for (std::size_t i = 0; i < lines.size(); ++i) EXPECT_EQ(lines[i].trial, static_cast<long>(i));

    const auto loaded = persistence::load_state(state, hash);
    ASSERT_EQ(loaded.status, LoadStatus::loaded) << loaded.message;
    next = static_cast<long>(loaded.state.next_trial);
    EXPECT_GE(next, 3);
    // A trial is reported only after its state is written, and the learner finishes the one in
    // hand before the daemon exits: the state is exactly the one after the last reported trial.
    EXPECT_EQ(next, lines.back().trial + 1);
    EXPECT_NE(log.find("next trial " + std::to_string(next)), std::string::npos) << log;
    EXPECT_TRUE(test::files_containing(state, ".tmp-").empty());
  }
  {
    Process d({kDaemon, cfg, "--trials", std::to_string(next + 2)}, dir + "/run2.out",
              dir + "/run2.err");
    const auto st = d.wait(60.0);
    const std::string log = d.err();
    ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
    ASSERT_EQ(test::resumed_at(log), std::optional<long>(next)) << log;
    EXPECT_NE(log.find("resuming from " + persistence::state_path(state) + " at trial"),
              std::string::npos)
        << log;
    const auto lines = test::trial_lines(log);
    ASSERT_EQ(lines.size(), 2U) << log;
    EXPECT_EQ(lines[0].trial, next);
    EXPECT_EQ(lines[1].trial, next + 1);
    const auto loaded = persistence::load_state(state, hash);
    ASSERT_EQ(loaded.status, LoadStatus::loaded) << loaded.message;
    EXPECT_EQ(loaded.state.next_trial, next + 2);
  }
}

TEST(DaemonProcess, ASecondSignalExitsAtOnceAndTheStateStaysLoadable) {
  // 10 Hz here: the second signal must reach the main thread before the loop's next tick has
  // completed the stop (after that the daemon is shutting down anyway), and a main thread that a
  // loaded machine holds back has up to 100 ms for it. SIGINT then SIGTERM, back to back: two
  // different signals, so they cannot merge into one pending signal as two SIGINTs sent within
  // microseconds can.
  const std::string dir = test::fresh_dir("second_signal");
  const std::string state = dir + "/state";
  // The shipped 5 s bring-up timeout: commissioning runs many SDO exchanges per tick, so a
  // 10 Hz loop commissions in well under it.
  const std::string cfg =
      test::fast_default_config(dir, state, 0, {{"period: 0.002 ", "period: 0.1 "}});
  const std::uint64_t hash = hash_of(cfg);
  Process d({kDaemon, cfg}, dir + "/run.out", dir + "/run.err");
  ASSERT_TRUE(test::wait_until([&] { return has_trial(d.err(), 0); }, 120.0)) << d.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // into trial 1
  d.signal(SIGINT);
  d.signal(SIGTERM);
  const auto st = d.wait(2.0);
  const std::string log = d.err();
  ASSERT_FALSE(st.timed_out) << log;
  EXPECT_TRUE(st.exited && st.code != 0) << test::describe(st) << "\n" << log;
  EXPECT_NE(log.find("second signal: exiting now"), std::string::npos) << log;
  const auto loaded = persistence::load_state(state, hash);
  ASSERT_EQ(loaded.status, LoadStatus::loaded) << loaded.message;
  EXPECT_GE(loaded.state.next_trial, 1);
}

namespace {

// After the kills: a run to a fixed number of trials resumes from the last state (its
// next_trial `next`) and finishes, and the killed writers' temporary files are gone.
void expect_a_final_run_resumes_and_finishes(const std::string& dir, const std::string& cfg,
                                             const std::string& state, std::uint64_t hash,
                                             long next) {
  const long total = next + 3;
  Process d({kDaemon, cfg, "--trials", std::to_string(total)}, dir + "/final.out",
            dir + "/final.err");
  const auto st = d.wait(60.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_EQ(test::resumed_at(log), std::optional<long>(next)) << log;
  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), 3U) << log;
  for (long k = 0; k < 3; ++k) EXPECT_EQ(lines[static_cast<std::size_t>(k)].trial, next + k);
  const auto loaded = persistence::load_state(state, hash);
  ASSERT_EQ(loaded.status, LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, total);
  // The temporary files of the killed writers were cleaned up by the next writes.
  EXPECT_TRUE(test::files_containing(state, ".tmp-").empty());
}

}  // namespace

TEST(DaemonProcess, KillNineFiftyTimesAlwaysLeavesALoadableStateThatOnlyMovesForward) {
  const std::string dir = test::fresh_dir("kill9");
  const std::string state = dir + "/state";
  // 100 Hz: about one trial per run, so that the 50 runs stay within the ~50 trials the paper
  // scenario is made for (its plants keep drifting; far beyond, the divergence guard trips).
  const std::string cfg =
      test::fast_default_config(dir, state, 0, {{"period: 0.002 ", "period: 0.01 "}});
  const std::uint64_t hash = hash_of(cfg);
  std::mt19937_64 rng(0x6b696c6c39ULL);
  std::uniform_real_distribution<double> delay_s(0.0, 1.5);

  constexpr int kKills = 50;
  long next = -1;          // the state's next_trial after the last kill; -1: none yet
  long max_reported = -1;  // highest trial any run reported (its state was written before)
  int mid_write = 0, absent = 0, hunted = 0, resume_lines = 0;
  const auto t_all = std::chrono::steady_clock::now();
  for (int i = 0; i < kKills; ++i) {
    const std::string err = dir + "/kill.err";
    Process d({kDaemon, cfg}, dir + "/kill.out", err);
    ASSERT_TRUE(d.started());
    const pid_t pid = d.pid();
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s(rng)));
    // Every third run: from there, kill the moment a state write is in progress (its temporary
    // file exists), which a uniform delay hits only rarely.
    if (i % 3 == 2) {
      ++hunted;
      const std::string tmp = ".tmp-" + std::to_string(pid);
      test::wait_until([&] { return !test::files_containing(state, tmp).empty(); }, 2.0, 2e-5);
    }
    const auto st = d.kill9();
    ASSERT_TRUE(!st.exited && st.code == SIGKILL)
        << "run " << i << " ended by itself: " << test::describe(st) << "\n"
        << test::slurp(err);
    if (!test::files_containing(state, ".tmp-" + std::to_string(pid)).empty()) ++mid_write;

    const std::string log = test::slurp(err);
    for (const auto& t : test::trial_lines(log)) max_reported = std::max(max_reported, t.trial);
    if (const auto r = test::resumed_at(log)) {
      ++resume_lines;
      EXPECT_EQ(*r, next) << "run " << i << " resumed elsewhere than the state left by the last";
    }
    const auto loaded = persistence::load_state(state, hash);
    ASSERT_NE(loaded.status, LoadStatus::refused) << "after kill " << i << ": " << loaded.message;
    if (loaded.status == LoadStatus::absent) {
      ++absent;
      EXPECT_EQ(next, -1) << "the state vanished after kill " << i;
      EXPECT_EQ(max_reported, -1) << "trial " << max_reported << " was reported, yet no state";
    } else {
      EXPECT_GE(loaded.state.next_trial, next) << "the state went backwards at kill " << i;
      EXPECT_GE(loaded.state.next_trial, max_reported + 1) << "a reported trial was lost";
      next = static_cast<long>(loaded.state.next_trial);
    }
    if (HasFatalFailure()) return;
  }
  const double kill_s = seconds_since(t_all);
  ASSERT_GE(next, 1) << "no trial ever finished in " << kKills << " runs";

  ASSERT_NO_FATAL_FAILURE(expect_a_final_run_resumes_and_finishes(dir, cfg, state, hash, next));

  std::printf(
      "kill -9 x %d in %.1f s: %d mid-write (temporary file left), %d hunted, %d with no "
      "state yet, %d resume lines checked; reached trial %ld\n",
      kKills, kill_s, mid_write, hunted, absent, resume_lines, next);
  RecordProperty("mid_write_kills", std::to_string(mid_write));
  RecordProperty("absent_kills", std::to_string(absent));
  RecordProperty("final_next_trial", std::to_string(next));
  // The hunted runs are meant to land in the state write; if none ever does, the test no longer
  // tests what it says.
  EXPECT_GE(mid_write, 1);
}

TEST(DaemonProcess, CheckConfigAcceptsTheShippedFilesAndNamesTheKeyOfABrokenOne) {
  const std::string dir = test::fresh_dir("check");
  for (const char* shipped : {"config/default.yaml", "config/vcan.yaml"}) {
    Process d({kDaemon, "--check-config", test::source_path(shipped)}, dir + "/check.out",
              dir + "/check.err");
    const auto st = d.wait(20.0);
    EXPECT_TRUE(st.exited && st.code == 0) << shipped << ": " << test::describe(st) << "\n"
                                           << d.out() << d.err();
    EXPECT_NE(d.out().find(": OK ("), std::string::npos) << shipped << ": " << d.out();
  }
  // The hardware example is refused until measured: exit 2, every placeholder listed.
  {
    const std::string example = test::source_path("config/hardware-example.yaml");
    Process d({kDaemon, "--check-config", example}, dir + "/check.out", dir + "/check.err");
    const auto st = d.wait(20.0);
    EXPECT_TRUE(st.exited && st.code == 2) << test::describe(st) << "\n" << d.err();
    EXPECT_NE(d.err().find("16 values in all are still to be measured"), std::string::npos)
        << d.out() << d.err();
  }
  struct Broken {
    std::string from, to, key;
  };
  const std::vector<Broken> broken{{"  q: 1000", "  qq: 1000", "qq"},
                                   {"period: 0.01 ", "period: fast ", "period"},
                                   {"node: 2", "node: 1", "node"},
                                   {"backend: simulated", "backend: can", "backend"}};
  for (const auto& b : broken) {
    // Its state_dir does not exist: --check-config must not create it.
    const std::string cfg = test::derived_config(
        dir, "broken.yaml", "config/default.yaml",
        {{b.from, b.to}, {"state_dir: out/state", "state_dir: " + dir + "/never"}});
    Process d({kDaemon, "--check-config", cfg}, dir + "/broken.out", dir + "/broken.err");
    const auto st = d.wait(20.0);
    const std::string err = d.err();
    EXPECT_TRUE(st.exited && st.code == 2) << b.to << ": " << test::describe(st) << "\n" << err;
    EXPECT_NE(err.find(cfg), std::string::npos) << b.to << ": the file is not named: " << err;
    EXPECT_NE(err.find(b.key), std::string::npos) << b.to << ": the key is not named: " << err;
    EXPECT_FALSE(test::fs::exists(dir + "/never"));
  }
}

// Issue 6: a corpus of broken files given to a real start (not --check-config): each exits 2,
// names the file and the key, and writes nothing (no state directory, no --out directory).
TEST(DaemonProcess, BrokenConfigurationsExitTwoNamingTheKeyAndWriteNothing) {
  const std::string dir = test::fresh_dir("broken_corpus");
  struct Broken {
    std::string name, from, to, key;
  };
  const std::vector<Broken> corpus{
      {"wrong type", "samples: 200", "samples: lots", "trial.samples"},
      {"missing key", "    node: 2\n", "\n", "axes[1].node"},
      {"unknown key", "  q: 1000", "  q: 1000\n  qq: 1", "learning.qq"},
      {"NaN", "  rho: 1.0e-3", "  rho: .nan", "learning.rho"},
      {"huge", "  q: 1000", "  q: 1.0e400", "learning.q"},
      {"negative period", "period: 0.01 ", "period: -0.01 ", "trial.period"},
      {"N = 0", "samples: 200", "samples: 0", "trial.samples"},
      {"duplicate node id", "node: 2", "node: 1", "node"},
      {"unreadable reference CSV", "reference: paper", "reference: missing.csv", "trial.reference"},
      {"bad DDS domain", "domain_id: 0 ", "domain_id: 999 ", "dds.domain_id"},
      {"missing DDS XML", "config: dds/loopback.xml", "config: nowhere.xml", "dds.config"},
      {"unknown DDS key", "  traces: true", "  traces: true\n  tracez: 1", "dds.tracez"},
  };
  for (const auto& b : corpus) {
    test::Replacements r{{b.from, b.to}, {"state_dir: out/state", "state_dir: " + dir + "/never"}};
    // The file is written elsewhere: the shipped DDS configuration by its absolute path.
    if (b.from != "config: dds/loopback.xml")
      r.push_back(
          {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")});
    const std::string cfg = test::derived_config(dir, "broken.yaml", "config/default.yaml", r);
    Process d({kDaemon, cfg, "--out", dir + "/never-out"}, dir + "/broken.out",
              dir + "/broken.err");
    const auto st = d.wait(20.0);
    const std::string err = d.err();
    EXPECT_TRUE(st.exited && st.code == 2) << b.name << ": " << test::describe(st) << "\n" << err;
    EXPECT_NE(err.find(cfg), std::string::npos) << b.name << ": the file is not named: " << err;
    EXPECT_NE(err.find(b.key), std::string::npos) << b.name << ": the key is not named: " << err;
    EXPECT_FALSE(test::fs::exists(dir + "/never")) << b.name << ": a state directory was made";
    EXPECT_FALSE(test::fs::exists(dir + "/never-out"))
        << b.name << ": an output directory was made";
  }
}

TEST(DaemonProcess, ARefusedStateExitsTwoUntouchedAndResetLearningKeepsItAside) {
  const std::string dir = test::fresh_dir("refused");
  const std::string state = dir + "/state";
  const std::string file = persistence::state_path(state);
  test::fs::create_directories(dir + "/a");
  test::fs::create_directories(dir + "/b");
  const std::string cfg_a = test::fast_default_config(dir + "/a", state, 1);
  // Another tracking weight: another learning hash, so A's state does not apply.
  const std::string cfg_b =
      test::fast_default_config(dir + "/b", state, 1, {{"  q: 1000", "  q: 2000"}});
  ASSERT_NE(hash_of(cfg_a), hash_of(cfg_b));
  {
    Process d({kDaemon, cfg_a}, dir + "/a.out", dir + "/a.err");
    const auto st = d.wait(60.0);
    ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
  }
  const std::string original = test::slurp(file);
  ASSERT_FALSE(original.empty());
  {
    Process d({kDaemon, cfg_b}, dir + "/b1.out", dir + "/b1.err");
    const auto st = d.wait(20.0);
    const std::string err = d.err();
    EXPECT_TRUE(st.exited && st.code == 2) << test::describe(st) << "\n" << err;
    EXPECT_NE(err.find(file), std::string::npos) << err;
    EXPECT_NE(err.find("--reset-learning"), std::string::npos) << err;
    EXPECT_TRUE(test::trial_lines(err).empty()) << err;
    EXPECT_EQ(test::slurp(file), original) << "the refused file was modified";
    EXPECT_TRUE(test::files_containing(state, ".reset-").empty());
  }
  {
    Process d({kDaemon, cfg_b, "--reset-learning"}, dir + "/b2.out", dir + "/b2.err");
    const auto st = d.wait(60.0);
    const std::string err = d.err();
    ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << err;
    EXPECT_FALSE(test::resumed_at(err).has_value()) << err;
    const auto lines = test::trial_lines(err);
    ASSERT_EQ(lines.size(), 1U) << err;
    EXPECT_EQ(lines[0].trial, 0) << "--reset-learning starts at trial 0";
    const auto aside = test::files_containing(state, ".reset-");
    ASSERT_EQ(aside.size(), 1U);
    EXPECT_EQ(test::slurp(aside[0]), original) << "the old state is kept aside as it was";
    EXPECT_NE(err.find(aside[0]), std::string::npos) << "the log names where it went: " << err;
    const auto b = persistence::load_state(state, hash_of(cfg_b));
    ASSERT_EQ(b.status, LoadStatus::loaded) << b.message;
    EXPECT_EQ(b.state.next_trial, 1);
    EXPECT_EQ(status_name(persistence::load_state(state, hash_of(cfg_a)).status), "refused");
  }
}

// Issue 6, bad input: a state file that is truncated, has a flipped bit, or was written by a newer
// version. The real daemon refuses each (exit 2, the file and the reason named, no trial run), the
// file is left as it was, and only --reset-learning starts afresh, keeping the damaged file aside.
TEST(DaemonProcess, DamagedStateFilesAreRefusedKeptAndOnlyResetLearningStartsAfresh) {
  struct Damage {
    const char* name;
    const char* reason;  // in the refusal message
    std::function<std::vector<std::uint8_t>(std::vector<std::uint8_t>)> apply;
  };
  const std::vector<Damage> damages = {
      {"truncated", "truncated",
       [](std::vector<std::uint8_t> b) {
         b.resize(b.size() / 2);
         return b;
       }},
      {"bit-flipped", "checksum",
       [](std::vector<std::uint8_t> b) {
         b[b.size() / 2] ^= 0x10;
         return b;
       }},
      {"newer-version", "newer",
       [](std::vector<std::uint8_t> b) {
         persistence::LearningState s;
         std::string error;
         if (!persistence::parse_state(b.data(), b.size(), s, error)) return b;
         s.format_version = persistence::kStateFormatVersion + 1;
         return persistence::serialize_state(s);
       }},
  };
  for (const auto& dmg : damages) {
    SCOPED_TRACE(dmg.name);
    const std::string dir = test::fresh_dir(std::string("damaged-") + dmg.name);
    const std::string state = dir + "/state";
    const std::string file = persistence::state_path(state);
    const std::string cfg = test::fast_default_config(dir, state, 1);
    {
      Process d({kDaemon, cfg}, dir + "/first.out", dir + "/first.err");
      const auto st = d.wait(60.0);
      ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
    }
    const std::string good = test::slurp(file);
    const std::vector<std::uint8_t> damaged =
        dmg.apply(std::vector<std::uint8_t>(good.begin(), good.end()));
    test::write_text(file, std::string(damaged.begin(), damaged.end()));
    const std::string bad = test::slurp(file);
    ASSERT_NE(bad, good);
    {
      Process d({kDaemon, cfg}, dir + "/refused.out", dir + "/refused.err");
      const auto st = d.wait(20.0);
      const std::string err = d.err();
      EXPECT_TRUE(st.exited && st.code == 2) << test::describe(st) << "\n" << err;
      EXPECT_NE(err.find(file), std::string::npos) << err;
      EXPECT_NE(err.find(dmg.reason), std::string::npos) << err;
      EXPECT_NE(err.find("--reset-learning"), std::string::npos) << err;
      EXPECT_TRUE(test::trial_lines(err).empty()) << "no trial on a refused state\n" << err;
      EXPECT_EQ(test::slurp(file), bad) << "the refused file was modified";
    }
    {
      Process d({kDaemon, cfg, "--reset-learning"}, dir + "/fresh.out", dir + "/fresh.err");
      const auto st = d.wait(60.0);
      const std::string err = d.err();
      ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << err;
      const auto lines = test::trial_lines(err);
      ASSERT_EQ(lines.size(), 1U) << err;
      EXPECT_EQ(lines[0].trial, 0) << "--reset-learning starts at trial 0";
      const auto aside = test::files_containing(state, ".reset-");
      ASSERT_EQ(aside.size(), 1U);
      EXPECT_EQ(test::slurp(aside[0]), bad) << "the damaged file is kept aside as it was";
    }
  }
}

// What a person reads at the end of a run: the summary in the log's format only (stdout empty),
// a word on a wake-up later than a whole period where the worst case is printed (the daemon is
// stopped for 150 ms mid-run: one wake-up at least that late at a 2 ms period), traces.csv with
// the first and the final trial; the machine-readable LOOPSTATS line only with --loopstats.
TEST(DaemonProcess, TheSummaryIsForAPersonAndLoopstatsOnlyOnRequest) {
  const std::string dir = test::fresh_dir("summary");
  const std::string cfg = test::fast_default_config(dir, dir + "/state", 3);
  {
    Process d({kDaemon, cfg, "--out", dir + "/out"}, dir + "/run1.out", dir + "/run1.err");
    ASSERT_TRUE(test::wait_until([&] { return has_trial(d.err(), 0); }, 60.0)) << d.err();
    d.signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    d.signal(SIGCONT);
    const auto st = d.wait(60.0);
    const std::string log = d.err();
    ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
    EXPECT_EQ(d.out(), "") << "stdout is for --loopstats only";
    EXPECT_NE(log.find("came later than a whole period (2 ms)"), std::string::npos) << log;
    const std::string traces = test::slurp(dir + "/out/traces.csv");
    EXPECT_EQ(traces.rfind("method,axis,k,r,y,y_true,y_filtered,u,trial\n", 0), 0U) << traces;
    EXPECT_NE(traces.find(",0\n"), std::string::npos) << "no row of the first trial";
    EXPECT_NE(traces.find(",2\n"), std::string::npos) << "no row of the final trial";
    EXPECT_EQ(traces.find(",1\n"), std::string::npos) << "a row of a middle trial";
  }
  Process d({kDaemon, cfg, "--trials", "4", "--loopstats"}, dir + "/run2.out", dir + "/run2.err");
  const auto st = d.wait(60.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
  const std::string out = d.out();
  EXPECT_EQ(out.rfind("LOOPSTATS cycles=", 0), 0U) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
}
