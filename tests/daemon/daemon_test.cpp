// The daemon in-process (Controller + simulated drives on the in-memory bus): end to end against
// the offline experiment, no allocation or lock in the loop, stop and resume bit for bit, and
// the safety cases injected through the simulated drives.
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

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

TEST(Daemon, EndToEndMatchesTheOfflineExperiment) {
  auto cfg = test::fast_config(test::fresh_dir("d_e2e"), 30);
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
    const double daemon_mae = test::mean_mae(reports, j, 20);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 20);
    EXPECT_LT(daemon_mae, 1.5 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.5) << "axis " << j;
    EXPECT_LT(reports.back().mae[j], 1.5 * offline.trials[29][j].mae) << "axis " << j;
  }
  // Lockstep drives and no fault injected: every sample arrives, in its own tick, however busy
  // the machine is. Any missing, late or rejected sample is the controller's or the bus's doing.
  EXPECT_EQ(h.lockstep_timeouts(), 0U);
  EXPECT_EQ(h.ctl().stats().missing_feedback.load(), 0U);
  EXPECT_EQ(h.ctl().stats().late_replies.load(), 0U);
  EXPECT_EQ(h.ctl().stats().rejected_samples.load(), 0U);
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
  // Learned state persisted after every trial: resume point is trial 30.
  const auto st = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(st.status, persistence::LoadStatus::loaded) << st.message;
  EXPECT_EQ(st.state.next_trial, 30);
}

TEST(Daemon, WithinTrialCorrectionConvergesAsTheOfflineExperiment) {
  // learning.within_trial: inverse in the loop, as akf-ilc-sim's akf-auto-wt (spec section 9).
  auto cfg = test::fast_config(test::fresh_dir("d_wt"), 30);
  cfg.learning.within_trial.mode = WithinTrialMode::inverse;
  for (auto& ax : cfg.axes) ax.within_trial = cfg.learning.within_trial;
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  ASSERT_EQ(reports.size(), 30U) << daemon::to_string(h.ctl().fault_reason());
  Scenario s = builtin_scenario("paper");
  s.trials = 30;
  const MethodRun offline = run_method(s, Method::akf_auto_wt);
  const MethodRun plain = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const double daemon_mae = test::mean_mae(reports, j, 20);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 20);
    EXPECT_LT(daemon_mae, 1.2 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.2) << "axis " << j;
    EXPECT_LT(daemon_mae, 0.6 * plain.steady_mae(static_cast<int>(j), 20)) << "axis " << j;
    EXPECT_DOUBLE_EQ(reports.front().axes[j].wt_gain, 0.0);  // off in trial 0
    EXPECT_GT(reports.back().axes[j].wt_active, 150);
  }
}

TEST(Daemon, TheStructureCheckKeepsTheCorrectionOffOnDrivesWithADelayAndSaysWhy) {
  // The drives apply each command one sample late (as config/scenarios/within-trial/delay.yaml);
  // the controller's models are the paper's first-order ones. Trial 1 runs uncorrected, its data
  // do not fit, and the correction never runs; the report and the log say why.
  auto cfg = test::fast_config(test::fresh_dir("d_wt_delay"), 6);
  cfg.learning.within_trial.mode = WithinTrialMode::inverse;
  for (auto& ax : cfg.axes) ax.within_trial = cfg.learning.within_trial;
  for (auto& d : cfg.bus.simulation.axes) d.plant.delay = 1;
  test::Harness h(cfg, nullptr);
  const auto reports = h.run();
  ASSERT_EQ(reports.size(), 6U) << daemon::to_string(h.ctl().fault_reason());
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_FALSE(reports[0].axes[j].wt_disabled);  // trial 0 (u = 0) cannot be judged
    EXPECT_NE(reports[1].axes[j].wt_event.find("do not fit the model's structure"),
              std::string::npos)
        << reports[1].axes[j].wt_event;
    for (const auto& r : reports) {
      EXPECT_DOUBLE_EQ(r.axes[j].wt_gain, 0.0) << "trial " << r.trial;
      EXPECT_EQ(r.axes[j].wt_active, 0) << "trial " << r.trial;
      if (r.trial >= 1) {
        EXPECT_TRUE(r.axes[j].wt_disabled) << "trial " << r.trial;
      }
    }
  }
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

class LoopAllocation : public ::testing::TestWithParam<WithinTrialMode> {};

TEST_P(LoopAllocation, NothingAndLocksNoMutexDuringATrial) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  auto cfg = test::fast_config(test::fresh_dir("d_alloc"), 4);
  for (auto& ax : cfg.axes) ax.within_trial.mode = GetParam();  // with the correction on, too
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

INSTANTIATE_TEST_SUITE_P(Daemon, LoopAllocation,
                         ::testing::Values(WithinTrialMode::off, WithinTrialMode::inverse),
                         [](const ::testing::TestParamInfo<WithinTrialMode>& p) {
                           return to_string(p.param);
                         });

namespace {
// N = 50 at 200 Hz: short trials. The paper's profile in 50 samples moves 4x as far per sample as
// in 200, beyond the shipped max_step (0.01 m): 0.05, as akf-ilcd's tests use for N = 50.
daemon::DaemonConfig shorter(daemon::DaemonConfig c) {
  c.trial.samples = 50;
  c.trial.reference = paper_reference(50);
  c.trial.period = 0.005;
  for (auto& ax : c.axes) ax.max_step = 0.05;
  return c;
}

/// Samples of the trials recorded without their reply (each would change its trial).
std::uint64_t bad_samples(const std::vector<daemon::TrialReport>& reports) {
  std::uint64_t n = 0;
  for (const auto& r : reports) n += r.bad_samples;
  return n;
}

struct StoppedRun {
  std::vector<daemon::TrialReport> reports;
  Lifecycle state = Lifecycle::init;
  int quick_stops = 0, disables = 0;
};

/// Stops the run ten ticks into trial 3. Where the stop lands is up to the scheduler of this
/// (ordinary) thread: the caller judges the trial it landed in, reports.size().
StoppedRun stop_in_trial_three(test::Harness& h) {
  h.ctl().start();
  while (!(h.ctl().next_trial() == 3 && h.ctl().state() == Lifecycle::running)) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const std::uint64_t running_from = h.ctl().cycles();
  while (h.ctl().cycles() < running_from + 10) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const std::size_t before = h.frames().size();
  h.ctl().request_stop();
  StoppedRun out;
  out.reports = h.wait();
  out.state = h.ctl().state();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // On the bus after the stop: a quick stop and a disable voltage to every drive.
  const auto frames = h.frames();
  for (std::size_t i = before; i < frames.size(); ++i) {
    const auto r = can::canopen::decode(frames[i]);
    if (const auto* p = r.get<can::canopen::Rpdo1>()) {
      if (p->controlword == can::cia402::cw::kQuickStopCommand) ++out.quick_stops;
      if (p->controlword == can::cia402::cw::kDisableVoltage) ++out.disables;
    }
  }
  return out;
}
}  // namespace

TEST(Daemon, StopMidTrialQuickStopsPersistsAndResumesBitForBit) {
  // Reference: six trials without interruption. Bit for bit needs every reply in its own tick in
  // all three runs, which the lockstep drives guarantee: any bad sample fails.
  const auto ref_cfg = shorter(test::fast_config(test::fresh_dir("d_ref"), 6));
  std::vector<daemon::TrialReport> ref;
  persistence::LearningState ref_final;
  {
    test::Harness h(ref_cfg, nullptr);
    ref = h.run();
    ref_final = h.ctl().learned_state();
  }
  ASSERT_EQ(ref.size(), 6U);
  for (const auto& r : ref) ASSERT_TRUE(r.learned) << "trial " << r.trial << " not learned from";
  EXPECT_EQ(bad_samples(ref), 0U);

  // Interrupted in trial 3 (or, on a busy machine, a later one): its state file resumes there.
  const std::string dir = test::fresh_dir("d_stop");
  const auto cfg = shorter(test::fast_config(dir, 6));
  std::size_t stopped_in = 0;
  {
    test::Harness h(cfg, nullptr);
    const StoppedRun s = stop_in_trial_three(h);
    stopped_in = s.reports.size();
    std::printf("stopped in trial %zu\n", stopped_in);
    ASSERT_GE(stopped_in, 3U);
    ASSERT_LT(stopped_in, 6U) << "the stop came after the last trial";
    EXPECT_EQ(s.state, Lifecycle::stopped);
    EXPECT_EQ(bad_samples(s.reports), 0U);
    EXPECT_EQ(s.quick_stops, 2);
    EXPECT_EQ(s.disables, 2);
  }
  const auto loaded = persistence::load_state(dir, daemon::learning_hash(cfg));
  ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, static_cast<std::int64_t>(stopped_in));
  test::Harness h(cfg, &loaded.state);
  const auto resumed = h.run();
  ASSERT_EQ(resumed.size(), 6U - stopped_in);
  EXPECT_EQ(bad_samples(resumed), 0U);
  for (std::size_t i = 0; i < resumed.size(); ++i) {
    const std::size_t t = stopped_in + i;
    EXPECT_EQ(resumed[i].trial, static_cast<std::int64_t>(t));
    for (std::size_t j = 0; j < 2; ++j)
      EXPECT_EQ(resumed[i].mae[j], ref[t].mae[j]) << "trial " << t;
  }
  const auto fin = h.ctl().learned_state();
  for (std::size_t j = 0; j < 2; ++j)
    EXPECT_EQ(fin.axes[j].get("input"), ref_final.axes[j].get("input"));
}

namespace {
struct FaultRun {
  std::vector<daemon::TrialReport> reports;
  Lifecycle state;
  FaultReason reason;
  std::vector<daemon::Event> events;
  std::uint64_t rejected, missing, late;
  std::uint64_t dropped;   ///< frames the drives' loss fault dropped (TPDO1 and heartbeats)
  std::uint64_t timeouts;  ///< SYNCs the lockstep drives did not take in time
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
  out.late = h.ctl().stats().late_replies.load();
  h.kill_drives();  // their counters are read once their thread has ended
  out.dropped = h.sim().stats().frames_dropped;
  out.timeouts = h.lockstep_timeouts();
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
  // Exactly one rejected sample and none missing: the lockstep drives lose nothing of their own.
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
  EXPECT_EQ(glitch.missing, 0U);
  EXPECT_EQ(clean.rejected + clean.missing, 0U);
  ASSERT_EQ(glitch.reports.size(), 6U);
  EXPECT_TRUE(glitch.reports[2].learned);
  // One sample learned as "no correction" instead of the glitch: the run stays close to the clean
  // one.
  EXPECT_LT(glitch.reports[5].mae[0], 2.0 * clean.reports[5].mae[0]);
}

TEST(DaemonSafety, HeavyFrameLossMeansTrialsAreNotLearnedFromAndNothingIsLost) {
  // The drives drop heartbeats as well: at the shipped 0.25 s timeout two lost in a row (1 % a
  // time, every 0.1 s) fault the run. This test is about the samples: 1 s needs ten in a row.
  const auto r = run_with(
      "d_drop",
      [](auto& c) {
        c.bus.simulation.faults.drop_fraction = 0.10;
        c.bus.heartbeat_timeout = 1.0;
      },
      4);
  EXPECT_GT(r.missing, 0U);
  EXPECT_LE(r.missing, r.dropped) << "every missing sample is a frame the drives dropped";
  ASSERT_EQ(r.reports.size(), 4U) << "ended in " << daemon::to_string(r.state) << " ("
                                  << daemon::to_string(r.reason) << ")";
  for (const auto& rep : r.reports)
    EXPECT_FALSE(rep.learned) << "trial " << rep.trial << " with about 10 % lost";
}

// Issue 6: 1 % of the drives' frames lost. Missing samples are marked and skipped by the filters,
// every trial is still learned from (about 2 of 201 samples lost, under max_bad_fraction), and
// the steady-state error stays within 2x of the lossless run's. The drives run in lockstep, so
// the loss is exactly the injected one: the run's verdict does not depend on the machine's load.
TEST(DaemonSafety, OnePercentFrameLossLearnsOnWithinTwiceTheLosslessError) {
  const auto set = [](double drop) {
    return [drop](daemon::DaemonConfig& c) {
      c.bus.simulation.faults.drop_fraction = drop;
      // What is tested is learning under loss, not the heartbeat: 0.35 s at the 0.1 s producer
      // period tolerates two lost heartbeats in a row. The shipped 0.25 s tolerates one, and at
      // 1 % loss two in a row (1e-4 a period) faulted about one run in 20 of this test (CI).
      c.bus.heartbeat_timeout = 0.35;
    };
  };
  // 6 s each when the machine is free; the timeout leaves room for a loaded one.
  const auto lossy = run_with("d_drop1", set(0.01), 30, 120.0);
  const auto clean = run_with("d_drop0", set(0.0), 30, 120.0);
  ASSERT_EQ(lossy.reports.size(), 30U)
      << daemon::to_string(lossy.state) << ": " << daemon::to_string(lossy.reason);
  ASSERT_EQ(clean.reports.size(), 30U)
      << daemon::to_string(clean.state) << ": " << daemon::to_string(clean.reason);
  EXPECT_EQ(lossy.state, Lifecycle::finished);
  EXPECT_GT(lossy.missing, 30U * 2U * 201U / 200U) << "about 1 % of 2 x 201 samples per trial";
  // Only what the drives dropped is missing (the rest of what they dropped were heartbeats), and
  // a lost sample is never taken for a late or impossible one; the lossless run misses nothing.
  EXPECT_LE(lossy.missing, lossy.dropped);
  EXPECT_EQ(lossy.late + lossy.rejected + lossy.timeouts, 0U);
  EXPECT_EQ(clean.missing + clean.late + clean.rejected + clean.timeouts, 0U);
  for (const auto& r : lossy.reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
  for (std::size_t j = 0; j < 2; ++j) {
    const double with_loss = test::mean_mae(lossy.reports, j, 20);
    const double without = test::mean_mae(clean.reports, j, 20);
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
