// The STATUS= lines: their exact text for a trial and for the events an operator must see, and
// no line for the per-trial state churn that would hide the trial's result.
#include <string>

#include <gtest/gtest.h>

#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/service/status.hpp>

using namespace akfilc;

namespace {

daemon::DaemonConfig two_axes() {
  return daemon::load_daemon_config(std::string(AKFILC_SOURCE_DIR) + "/config/default.yaml");
}

daemon::Event state(daemon::Lifecycle s, int trial) {
  daemon::Event e;
  e.type = daemon::Event::Type::state;
  e.state = s;
  e.trial = trial;
  return e;
}

}  // namespace

TEST(ServiceStatus, TrialLineNamesTheAxesAndTheirMae) {
  const auto cfg = two_axes();
  ASSERT_EQ(cfg.axes.size(), 2U);
  daemon::TrialReport r;
  r.trial = 12;
  r.mae = {1.23e-4, 2.34e-5};
  EXPECT_EQ(service::trial_status(r, cfg), "trial 12: MAE X 1.2e-04 Y 2.3e-05");
  r.learned = false;
  EXPECT_EQ(service::trial_status(r, cfg), "trial 12: MAE X 1.2e-04 Y 2.3e-05 (not learned)");
}

TEST(ServiceStatus, FaultsSayWhatWhereAndWhen) {
  const auto cfg = two_axes();
  daemon::Event e;
  e.type = daemon::Event::Type::fault;
  e.reason = daemon::FaultReason::following_error;
  e.axis = 1;
  e.trial = 7;
  e.value = 0.01234;
  EXPECT_EQ(service::event_status(e, cfg),
            "FAULT in trial 7: following error above the axis limit on axis Y (0.0123 m); drives "
            "quick-stopped and disabled");
  e.reason = daemon::FaultReason::emcy;
  e.axis = 0;
  e.code = 0x2310;
  EXPECT_EQ(service::event_status(e, cfg),
            "FAULT in trial 7: EMCY from a drive on axis X (error code 0x2310); drives "
            "quick-stopped and disabled");
  e.reason = daemon::FaultReason::heartbeat_lost;
  e.axis = -1;
  EXPECT_EQ(service::event_status(e, cfg),
            "FAULT in trial 7: drive heartbeat lost; drives quick-stopped and disabled");
  // The Fault state that follows the fault event must not overwrite its reason.
  EXPECT_FALSE(service::event_status(state(daemon::Lifecycle::fault, 7), cfg).has_value());
}

TEST(ServiceStatus, StateChangesButNotThePerTrialChurn) {
  const auto cfg = two_axes();
  using L = daemon::Lifecycle;
  for (const L s : {L::init, L::homing, L::running, L::learning})
    EXPECT_FALSE(service::event_status(state(s, 3), cfg).has_value()) << daemon::to_string(s);
  EXPECT_EQ(service::event_status(state(L::idle, 0), cfg), "drives enabled, at trial 0");
  EXPECT_EQ(service::event_status(state(L::stopped, 4), cfg),
            "stopped in trial 4; drives disabled");
  EXPECT_EQ(service::event_status(state(L::finished, 50), cfg), "finished (next trial 50)");
  EXPECT_TRUE(service::event_status(state(L::connecting, 0), cfg).has_value());
  daemon::Event late;
  late.type = daemon::Event::Type::learning_late;
  late.trial = 9;
  EXPECT_EQ(service::event_status(late, cfg),
            "learning is late for trial 9: the axes wait at home");
  daemon::Event rt;
  rt.type = daemon::Event::Type::realtime;
  EXPECT_FALSE(service::event_status(rt, cfg).has_value());
}

TEST(ServiceStatus, AnUnsavedStateSaysSoAndNamesTheTrialOnDisk) {
  daemon::PersistStatus p;
  p.on_disk_next_trial = 3;
  p.learned_next_trial = 5;
  EXPECT_EQ(service::persist_note(p), "");  // on disk: nothing to add
  EXPECT_EQ(service::on_disk_text(p),
            "the state on disk resumes at trial 3 (learned up to trial 2)");
  p.unsaved = true;
  p.last_error = "No space left on device";
  EXPECT_EQ(service::persist_note(p),
            "; LEARNED STATE NOT SAVED (No space left on device): the state on disk resumes at "
            "trial 3 (learned up to trial 2)");
  p.holding = true;
  p.on_disk_next_trial = -1;
  EXPECT_EQ(service::persist_note(p),
            "; HOLDING AT HOME until the learned state can be written (No space left on device): "
            "no learned state on disk (a restart starts at trial 0)");
  p.on_disk_next_trial = 0;
  EXPECT_EQ(service::on_disk_text(p), "the state on disk resumes at trial 0 (nothing learned)");
}
