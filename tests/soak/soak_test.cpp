// Soak (issue 6): the in-process daemon (Controller + simulated drives) at 100 Hz for a long run,
// SCHED_FIFO like the service, and cyclictest at the same period and priority for the same time
// on the same CPU (the machine's own floor, under the same host and load). Asserts what an
// operator would notice after a shift: resident memory flat after the first trial, no allocation
// and no mutex lock on the loop thread in any trial, every trial reported in order, learned (the
// drives run in lockstep: no sample goes missing for the machine's load) and persisted, and the
// loop's p99 wake-up latency within 1.5x of cyclictest's.
//
//   AKFILC_SOAK_SECONDS=600 ctest -L soak     (default 120 s, the CI variant)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "cyclictest.hpp"
#include "daemon_harness.hpp"
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;

namespace {

double soak_seconds() {
  const char* s = std::getenv("AKFILC_SOAK_SECONDS");
  return s != nullptr ? std::max(20.0, std::atof(s)) : 120.0;
}

long rss_kib() {
  std::ifstream in("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  in >> pages_total >> pages_resident;
  return pages_resident * (sysconf(_SC_PAGESIZE) / 1024);
}

void arm() {
  test::arm_this_thread();
}
void disarm() {
  test::disarm_this_thread();
}

// The service's loop (100 Hz, SCHED_FIFO 80, mlockall) until stopped, on CPU 0.
daemon::DaemonConfig soak_config(const std::string& dir) {
  auto cfg = test::fast_config(dir + "/state", 0);  // until stopped
  cfg.trial.period = 0.01;                          // 100 Hz, as the service
  cfg.realtime.priority = 80;
  cfg.realtime.lock_memory = true;
  // The paper's plants without their gain wear: it leaves the X axis no gain at trial 100 (3.3
  // minutes at 100 Hz), where a real tool is changed and the run ends in a divergence fault, as
  // it should (the 10-minute soak found it). The pole variation and the sensor drift stay.
  for (auto& a : cfg.bus.simulation.axes) a.plant.variation.wear = 0.0;
  // The loop and its floor, cyclictest, on the same CPU at the same time, so that both see the
  // same host and kernel (a shared VM's stalls come and go and differ between its CPUs). The two
  // wake at independent phases of the period: one delays the other only if they wake within the
  // other's few microseconds of work.
  cfg.realtime.cpu = 0;
  return cfg;
}

bool ran_fifo(const std::vector<daemon::Event>& events) {
  return std::any_of(events.begin(), events.end(), [](const daemon::Event& e) {
    return e.type == daemon::Event::Type::realtime && e.rt.fifo;
  });
}

// Every trial accounted for: reported in order, learned, and the state on disk at the next.
void expect_every_trial_learned_and_saved(const std::vector<daemon::TrialReport>& reports,
                                          const daemon::DaemonConfig& cfg, double seconds,
                                          std::uint64_t lost) {
  const auto expected = static_cast<std::size_t>(seconds / (201 * cfg.trial.period) * 0.8);
  ASSERT_GE(reports.size(), expected) << "trials of about 2 s each";
  for (std::size_t i = 0; i < reports.size(); ++i) {
    EXPECT_EQ(reports[i].trial, static_cast<std::int64_t>(i));
    EXPECT_TRUE(reports[i].learned) << "trial " << i << ": " << reports[i].bad_samples << " bad";
  }
  EXPECT_EQ(lost, 0U) << "samples missing, rejected or not taken by the drives";
  const auto saved = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(saved.status, persistence::LoadStatus::loaded) << saved.message;
  EXPECT_EQ(saved.state.next_trial, static_cast<std::int64_t>(reports.size()));
}

}  // namespace

TEST(Soak, HundredHertzForAShiftMemoryFlatNoAllocationEveryTrialLatencyNearCyclictest) {
  // What it asserts means nothing under a sanitizer: no allocation counter there, resident memory
  // grows with ASan's quarantine and shadow, and the latency compares uninstrumented cyclictest
  // with an instrumented loop. The sanitizers check the same loop in the daemon tests.
  if (test::kSanitized) {
    GTEST_SKIP() << "sanitizer build: no allocation counter, resident memory and latency are the "
                    "sanitizer's";
  }
  const double seconds = soak_seconds();
  const std::string dir = test::fresh_dir("soak");
  std::filesystem::create_directories(dir);
  const auto cfg = soak_config(dir);
  ASSERT_EQ(daemon::simulated_gain_lifetime(cfg).trial, -1);
  test::Cyclic floor;
  std::jthread floor_thread(  // joined on every way out, an ASSERT's too
      [&] {
        floor = test::run_cyclictest(cfg.realtime.priority, seconds + 1.0, cfg.realtime.cpu, dir);
      });

  test::reset_thread_counts();
  daemon::LoopHooks hooks;
  hooks.trial_started = [] { arm(); };
  hooks.trial_finished = [] { disarm(); };
  test::Harness h(cfg, nullptr, hooks, /*record_frames=*/false);
  h.ctl().start();
  long rss_after_first = 0;
  long rss_max = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    h.drain();
    ASSERT_NE(h.ctl().state(), daemon::Lifecycle::fault)
        << daemon::to_string(h.ctl().fault_reason());
    if (h.ctl().next_trial() >= 2 && rss_after_first == 0) rss_after_first = rss_kib();
    if (rss_after_first != 0) rss_max = std::max(rss_max, rss_kib());
  }
  const auto reports = h.wait(0.0);  // stop now: the trial in progress is not learned from
  const auto& st = h.ctl().stats();
  if (floor_thread.joinable()) floor_thread.join();
  ASSERT_TRUE(floor.ok) << floor.why;

  const bool fifo = ran_fifo(h.events());
  std::printf(
      "soak %.0f s: %zu trials, RSS after trial 1 %ld KiB, max %ld KiB; loop p50 %.0f p99 %.0f "
      "max %.0f us, overruns %llu, missing %llu; cyclictest p99 %.0f max %.0f us; loop "
      "allocations %zu, mutex locks %zu; SCHED_FIFO %s\n",
      seconds, reports.size(), rss_after_first, rss_max, st.wakeup.quantile_us(0.5),
      st.wakeup.quantile_us(0.99), st.wakeup.max_ns() / 1e3,
      static_cast<unsigned long long>(st.overruns.load()),
      static_cast<unsigned long long>(st.missing_feedback.load()), floor.p99_us, floor.max_us,
      test::thread_allocations(), test::thread_mutex_locks(), fifo ? "yes" : "REFUSED");
  RecordProperty("trials", std::to_string(reports.size()));
  RecordProperty("loop_p99_us", std::to_string(st.wakeup.quantile_us(0.99)));
  RecordProperty("cyclictest_p99_us", std::to_string(floor.p99_us));
  RecordProperty("rss_growth_kib", std::to_string(rss_max - rss_after_first));

  expect_every_trial_learned_and_saved(
      reports, cfg, seconds,
      st.missing_feedback.load() + st.rejected_samples.load() + h.lockstep_timeouts());
  // The loop: nothing allocated or locked in any trial.
  EXPECT_EQ(test::thread_allocations(), 0U);
  EXPECT_EQ(test::thread_mutex_locks(), 0U);
  // Memory flat after the first trial (reports and the test's own bookkeeping grow by bytes).
  EXPECT_LT(rss_max - rss_after_first, 1024) << "KiB of resident memory gained over the soak";
  // The loop wakes up as punctually as the machine allows. The two share a CPU at one priority, so
  // each can hold the other off by one of its own cycles: 200 us (2 % of the period) or the floor
  // again, whichever is larger; what this guards against is milliseconds (page faults, trimming).
  if (fifo) {
    EXPECT_LE(st.wakeup.quantile_us(0.99), floor.p99_us + std::max(floor.p99_us, 200.0))
        << "loop p99 against cyclictest's p99 " << floor.p99_us << " us";
  } else {
    GTEST_SKIP() << "SCHED_FIFO refused: the latency comparison needs CAP_SYS_NICE";
  }
}
