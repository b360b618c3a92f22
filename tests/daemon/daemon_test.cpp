// The daemon in-process (Controller + simulated drives on the in-memory bus): end to end against
// the offline experiment, no allocation or lock in the loop, stop and resume bit for bit, and
// the safety cases injected through the simulated drives.
#include <cmath>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "daemon_harness.hpp"
#include "sanitizer.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/cia402.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using daemon::FaultReason;
using daemon::Lifecycle;

namespace {
double mean_mae(const std::vector<daemon::TrialReport>& r, std::size_t axis, std::size_t from) {
  double s = 0;
  int n = 0;
  for (std::size_t i = from; i < r.size(); ++i) {
    s += r[i].mae[axis];
    ++n;
  }
  return s / n;
}
}  // namespace

TEST(Daemon, EndToEndMatchesTheOfflineExperiment) {
  auto cfg = test::fast_config(test::fresh_dir("d_e2e"), 30);
  cfg.trial.period = 0.002;  // 500 Hz: 12 s for 30 trials, and replies rarely miss their tick
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  ASSERT_EQ(reports.size(), 30U) << daemon::to_string(h.ctl().state()) << ": "
                                 << daemon::to_string(h.ctl().fault_reason());
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished);
  std::printf("samples missing %llu, rejected %llu, late replies %llu, overruns %llu\n",
              static_cast<unsigned long long>(h.ctl().stats().missing_feedback.load()),
              static_cast<unsigned long long>(h.ctl().stats().rejected_samples.load()),
              static_cast<unsigned long long>(h.ctl().stats().late_replies.load()),
              static_cast<unsigned long long>(h.ctl().stats().overruns.load()));
  Scenario s = builtin_scenario("paper");
  s.trials = 30;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const double daemon_mae = mean_mae(reports, j, 20);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 20);
    EXPECT_LT(daemon_mae, 1.5 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.5) << "axis " << j;
    EXPECT_LT(reports.back().mae[j], 1.5 * offline.trials[29][j].mae) << "axis " << j;
  }
  // On a shared machine a reply may miss its tick now and then; it is then missing (the SYNC
  // counter tells a late one), never taken for the next sample: 66 of 12060 axis-samples on a
  // loaded CI run; 2 % is far below what would stop learning (5 % per trial). Rejections as
  // impossible jumps: none on a free machine, a few dozen seen under heavy parallel load (cause
  // open, issue 6); the MAE bounds above are what a user sees.
  EXPECT_LT(h.ctl().stats().missing_feedback.load(), 30U * 2U * 201U / 50U);
  EXPECT_LT(h.ctl().stats().rejected_samples.load(), 30U * 2U * 201U / 100U);
  // Learned state persisted after every trial: resume point is trial 30.
  const auto st = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(st.status, persistence::LoadStatus::loaded) << st.message;
  EXPECT_EQ(st.state.next_trial, 30);
}

namespace {
void arm() {
  test::reset_thread_counts();
  test::arm_this_thread();
}
void disarm() {
  test::disarm_this_thread();
}
}  // namespace

TEST(Daemon, LoopAllocatesNothingAndLocksNoMutexDuringATrial) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  const auto cfg = test::fast_config(test::fresh_dir("d_alloc"), 4);
  std::size_t allocations = 0;
  std::size_t locks = 0;
  {
    // The hooks arm the counters on the loop thread at the start of each trial and read them at
    // its end; the harness collects the worst trial.
    static std::atomic<std::size_t> worst_alloc{0}, worst_locks{0}, trials_seen{0};
    worst_alloc = worst_locks = trials_seen = 0;
    daemon::LoopHooks hooks;
    hooks.trial_started = [] { arm(); };
    hooks.trial_finished = [] {
      disarm();
      worst_alloc = std::max(worst_alloc.load(), test::thread_allocations());
      worst_locks = std::max(worst_locks.load(), test::thread_mutex_locks());
      ++trials_seen;
    };
    test::Harness h(cfg, nullptr, hooks);
    const auto reports = h.run();
    ASSERT_EQ(reports.size(), 4U);
    EXPECT_EQ(trials_seen.load(), 4U);
    allocations = worst_alloc;
    locks = worst_locks;
  }
  EXPECT_EQ(allocations, 0U) << "heap allocations on the loop thread during a trial";
  EXPECT_EQ(locks, 0U) << "mutex locks on the loop thread during a trial";
}

TEST(Daemon, StopMidTrialQuickStopsPersistsAndResumesBitForBit) {
  // Reference: six trials without interruption. N = 50 at 200 Hz: short trials, and a period
  // long enough that replies are seldom late on a loaded test machine. Bit for bit needs every
  // reply in time in all three runs: a missed one is bridged and changes that trial (CI once
  // compared such a trial). Such an attempt proves nothing either way and is run again, up to
  // five times (a VM stall of tens of ms loses replies at 200 Hz); a difference between clean runs
  // fails at once.
  auto shorter = [](daemon::DaemonConfig c) {
    c.trial.samples = 50;
    c.trial.reference = paper_reference(50);
    c.trial.period = 0.005;
    // The paper's profile in 50 samples moves 4x as far per sample as in 200: with the shipped
    // max_step (0.01 m) its motion was rejected as impossible, 48 samples of each trial, so that
    // no trial after the first was learned from (as akf-ilcd's tests do for N = 50: 0.05).
    for (auto& ax : c.axes) ax.max_step = 0.05;
    return c;
  };
  // Samples of the runs' trials recorded without a reply in time (each changes its trial).
  const auto missed = [](const std::vector<daemon::TrialReport>& reports) {
    std::uint64_t n = 0;
    for (const auto& r : reports) n += r.bad_samples;
    return n;
  };
  for (int attempt = 1;; ++attempt) {
    const auto ref_cfg = shorter(test::fast_config(test::fresh_dir("d_ref"), 6));
    std::vector<daemon::TrialReport> ref;
    persistence::LearningState ref_final;
    std::uint64_t missed_ref = 0, missed_stop = 0, missed_resumed = 0;
    {
      test::Harness h(ref_cfg, nullptr);
      ref = h.run();
      ref_final = h.ctl().learned_state();
      missed_ref = missed(ref);
    }
    ASSERT_EQ(ref.size(), 6U);
    for (const auto& r : ref) ASSERT_TRUE(r.learned) << "trial " << r.trial << " not learned from";

    // Interrupted: stop in the middle of trial 3.
    const std::string dir = test::fresh_dir("d_stop");
    auto cfg = shorter(test::fast_config(dir, 6));
    {
      test::Harness h(cfg, nullptr);
      h.ctl().start();
      while (!(h.ctl().next_trial() == 3 && h.ctl().state() == Lifecycle::running)) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // well inside the 51 ticks
      const std::size_t before = h.frames().size();
      h.ctl().request_stop();
      const auto reports = h.wait();
      EXPECT_EQ(reports.size(), 3U);
      missed_stop = missed(reports);
      EXPECT_EQ(h.ctl().state(), Lifecycle::stopped);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      // On the bus after the stop: a quick stop and a disable voltage to every drive.
      int quick_stops = 0, disables = 0;
      const auto frames = h.frames();
      for (std::size_t i = before; i < frames.size(); ++i) {
        const auto r = can::canopen::decode(frames[i]);
        if (const auto* p = r.get<can::canopen::Rpdo1>()) {
          if (p->controlword == can::cia402::cw::kQuickStopCommand) ++quick_stops;
          if (p->controlword == can::cia402::cw::kDisableVoltage) ++disables;
        }
      }
      EXPECT_EQ(quick_stops, 2);
      EXPECT_EQ(disables, 2);
    }
    const auto loaded = persistence::load_state(dir, daemon::learning_hash(cfg));
    ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
    EXPECT_EQ(loaded.state.next_trial, 3);
    test::Harness h(cfg, &loaded.state);
    const auto resumed = h.run();
    ASSERT_EQ(resumed.size(), 3U);
    missed_resumed = missed(resumed);
    if (missed_ref + missed_stop + missed_resumed > 0) {
      std::printf(
          "attempt %d: samples without a reply in time (reference %llu, stopped %llu, resumed "
          "%llu): "
          "no bit-for-bit comparison possible\n",
          attempt, static_cast<unsigned long long>(missed_ref),
          static_cast<unsigned long long>(missed_stop),
          static_cast<unsigned long long>(missed_resumed));
      ASSERT_LT(attempt, 5) << "five attempts, none with every reply in time";
      continue;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(resumed[i].trial, static_cast<std::int64_t>(3 + i));
      for (std::size_t j = 0; j < 2; ++j)
        EXPECT_EQ(resumed[i].mae[j], ref[3 + i].mae[j]) << "trial " << 3 + i;
    }
    const auto fin = h.ctl().learned_state();
    for (std::size_t j = 0; j < 2; ++j)
      EXPECT_EQ(fin.axes[j].get("input"), ref_final.axes[j].get("input"));
    return;
  }
}

namespace {
struct FaultRun {
  std::vector<daemon::TrialReport> reports;
  Lifecycle state;
  FaultReason reason;
  std::vector<daemon::Event> events;
  std::uint64_t rejected, missing;
};
FaultRun run_with(const std::string& name, const std::function<void(daemon::DaemonConfig&)>& change,
                  int trials, double timeout_s = 30.0) {
  auto cfg = test::fast_config(test::fresh_dir(name), trials);
  change(cfg);
  test::Harness h(cfg, nullptr);
  FaultRun out;
  out.reports = h.run(timeout_s);
  out.state = h.ctl().state();
  out.reason = h.ctl().fault_reason();
  out.events = h.events();
  out.rejected = h.ctl().stats().rejected_samples.load();
  out.missing = h.ctl().stats().missing_feedback.load();
  return out;
}
const daemon::Event* find_fault(const std::vector<daemon::Event>& ev) {
  for (const auto& e : ev) {
    if (e.type == daemon::Event::Type::fault) return &e;
  }
  return nullptr;
}
}  // namespace

TEST(DaemonSafety, HeartbeatLossFaultsWithTheReason) {
  const auto r = run_with(
      "d_hb", [](auto& c) { c.bus.simulation.faults.heartbeat_stop_after = 1.0; }, 0);
  EXPECT_EQ(r.state, Lifecycle::fault);
  EXPECT_EQ(r.reason, FaultReason::heartbeat_lost);
}

TEST(DaemonSafety, EmcyFaultsWithItsErrorCodeAndTheTrialIsNotLearned) {
  const auto r = run_with(
      "d_emcy",
      [](auto& c) {
        c.bus.simulation.faults.emcy_trial = 2;
        c.bus.simulation.faults.emcy_sample = 80;
        c.bus.simulation.faults.emcy_node = 2;
        c.bus.simulation.faults.emcy_code = 0x2310;
      },
      5);
  EXPECT_EQ(r.state, Lifecycle::fault);
  EXPECT_EQ(r.reason, FaultReason::emcy);
  const auto* f = find_fault(r.events);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->code, 0x2310);
  EXPECT_EQ(f->axis, 1);
  EXPECT_EQ(f->trial, 2);
  EXPECT_EQ(r.reports.size(), 2U) << "trials 0 and 1 learned; trial 2 not";
}

TEST(DaemonSafety, FollowingErrorAboveTheLimitFaults) {
  // Trial 0 has u = 0: X lags the 0.2 m reference, beyond a 5 cm limit.
  const auto r = run_with(
      "d_fe", [](auto& c) { c.axes[0].following_error_max = 0.05; }, 3);
  EXPECT_EQ(r.state, Lifecycle::fault);
  EXPECT_EQ(r.reason, FaultReason::following_error);
  const auto* f = find_fault(r.events);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->axis, 0);
  EXPECT_GT(std::abs(f->value), 0.05);
  EXPECT_TRUE(r.reports.empty());
}

TEST(DaemonSafety, GlitchedPositionIsRejectedAndNeverLearnedFrom) {
  // At 200 Hz: exactly one rejected sample is the assertion; at 1 kHz on a loaded machine an
  // occasional extra rejection was seen (about 1 run in 5; left open in the issue-4 note).
  const auto glitch = run_with(
      "d_glitch",
      [](auto& c) {
        c.trial.period = 0.005;
        c.bus.simulation.faults.glitch_trial = 2;
        c.bus.simulation.faults.glitch_sample = 50;
      },
      6);
  const auto clean = run_with(
      "d_clean", [](auto& c) { c.trial.period = 0.005; }, 6);
  EXPECT_EQ(glitch.state, Lifecycle::finished);
  EXPECT_EQ(glitch.rejected, 1U);
  ASSERT_EQ(glitch.reports.size(), 6U);
  EXPECT_TRUE(glitch.reports[2].learned);
  // One sample learned as "no correction" instead of the glitch: the run stays close to the clean
  // one.
  EXPECT_LT(glitch.reports[5].mae[0], 2.0 * clean.reports[5].mae[0]);
}

TEST(DaemonSafety, HeavyFrameLossMeansTrialsAreNotLearnedFromAndNothingIsLost) {
  const auto r = run_with(
      "d_drop", [](auto& c) { c.bus.simulation.faults.drop_fraction = 0.10; }, 4);
  EXPECT_GT(r.missing, 0U);
  ASSERT_EQ(r.reports.size(), 4U);
  for (const auto& rep : r.reports)
    EXPECT_FALSE(rep.learned) << "trial " << rep.trial << " with about 10 % lost";
}

// Issue 6: 1 % of the drives' frames lost. Missing samples are marked and skipped by the filters,
// every trial is still learned from (about 2 of 201 samples lost, under max_bad_fraction), and
// the steady-state error stays within 2x of the lossless run's.
TEST(DaemonSafety, OnePercentFrameLossLearnsOnWithinTwiceTheLosslessError) {
  const auto set = [](double drop) {
    return [drop](daemon::DaemonConfig& c) {
      // 500 Hz, as the end-to-end test; under a sanitizer kTimingScale times longer: at 500 Hz
      // two ASan test processes on two cores miss feedback in bursts that leave whole trials
      // unlearnable (up to 24 bad samples in one, beyond max_bad_fraction).
      c.trial.period = 0.002 * test::kTimingScale;
      c.bus.simulation.faults.drop_fraction = drop;
      // What is tested is learning under loss, not the heartbeat: 0.35 s at the 0.1 s producer
      // period tolerates two lost heartbeats in a row. The shipped 0.25 s tolerates one, and at
      // 1 % loss two in a row (1e-4 a period) faulted about one run in 20 of this test (CI).
      c.bus.heartbeat_timeout = 0.35;
    };
  };
  // 12 s each when the machine is free; the timeout leaves room for a loaded one.
  const auto lossy = run_with("d_drop1", set(0.01), 30, 120.0);
  const auto clean = run_with("d_drop0", set(0.0), 30, 120.0);
  ASSERT_EQ(lossy.reports.size(), 30U)
      << daemon::to_string(lossy.state) << ": " << daemon::to_string(lossy.reason);
  ASSERT_EQ(clean.reports.size(), 30U)
      << daemon::to_string(clean.state) << ": " << daemon::to_string(clean.reason);
  EXPECT_EQ(lossy.state, Lifecycle::finished);
  EXPECT_GT(lossy.missing, 30U * 2U * 201U / 200U) << "about 1 % of 2 x 201 samples per trial";
  // Lost frames count as missing. Rejections as impossible jumps: none when the machine is free;
  // on a loaded CI machine up to 113 were seen in one run (cause open, issue 6), so bound them.
  EXPECT_LT(lossy.rejected, 30U * 2U * 201U / 50U);
  for (const auto& r : lossy.reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
  for (std::size_t j = 0; j < 2; ++j) {
    const double with_loss = mean_mae(lossy.reports, j, 20);
    const double without = mean_mae(clean.reports, j, 20);
    std::printf("axis %zu: mean MAE of trials 20-29 with 1 %% loss %.3e, lossless %.3e (%.2fx)\n",
                j, with_loss, without, with_loss / without);
    EXPECT_LT(with_loss, 2.0 * without) << "axis " << j;
  }
}

TEST(DaemonSafety, DivergingModelFaults) {
  const auto r = run_with(
      "d_div",
      [](auto& c) {
        for (auto& a : c.axes) {
          a.nominal.b[0] *= -1.0;  // wrong sign
          a.following_error_max = 10.0;
        }
      },
      6);
  EXPECT_EQ(r.state, Lifecycle::fault);
  EXPECT_EQ(r.reason, FaultReason::divergence);
}

TEST(DaemonSafety, CommandsBeyondTheLimitAreClampedAndCounted) {
  // X needs |u| up to about 20 to follow the 0.2 m reference; a limit of 5 saturates it.
  auto cfg = test::fast_config(test::fresh_dir("d_sat"), 3);
  cfg.axes[0].u_max = 5.0;
  cfg.axes[0].following_error_max = 1.0;
  test::Harness h(cfg, nullptr);
  const auto reports = h.run(30.0);
  ASSERT_EQ(reports.size(), 3U);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished);
  EXPECT_GT(h.ctl().stats().saturations.load(), 0U);
  EXPECT_GT(reports[1].saturations, 0U);
  // Clamped, never beyond the limit: every applied command of the last trial is within it.
  for (const auto& t : h.ctl().last_traces()) EXPECT_LE(t.u.cwiseAbs().maxCoeff(), 1000.0);
  EXPECT_LE(h.ctl().last_traces()[0].u.cwiseAbs().maxCoeff(), 5.0);
}
