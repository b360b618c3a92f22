// akf-ilc-exporter's fleet model without DDS (label unit): samples of the generated types in,
// metric families out, as the HTTP server serializes them.

#include "exporter/fleet.hpp"

#include <cmath>
#include <prometheus/text_serializer.h>

#include <gtest/gtest.h>

namespace {

using akfilc::apps::exporter::Fleet;
using akfilc::apps::exporter::valid_utf8;

akfilc_dds_TrialStatus status(const char* machine, const char* axis, long long trial,
                              bool learned = true, double mae = 1e-4) {
  akfilc_dds_TrialStatus s{};
  s.machine_id = const_cast<char*>(machine);
  s.axis = const_cast<char*>(axis);
  s.trial = trial;
  s.learned = learned;
  s.mae = mae;
  s.predictor = const_cast<char*>("trend");
  return s;
}

akfilc_dds_ControllerState state(const char* machine, akfilc_dds_Lifecycle st,
                                 const char* fault = "") {
  akfilc_dds_ControllerState s{};
  s.machine_id = const_cast<char*>(machine);
  s.state = st;
  s.fault = const_cast<char*>(fault);
  s.version = const_cast<char*>("0.1.0");
  s.trial = 7;
  return s;
}

/// The exposition text, as a scrape gets it.
std::string text(const Fleet& f) {
  return prometheus::TextSerializer().Serialize(f.Collect());
}

/// The value of the line `series` ("name{labels}") in the exposition, or NaN when absent.
double value(const std::string& exposition, const std::string& series) {
  const auto at = exposition.find("\n" + series + " ");
  if (at == std::string::npos) return std::nan("");
  return std::stod(exposition.substr(at + series.size() + 2));
}

TEST(Fleet, CountsEachTrialOnceAndShowsRepeatsAndGaps) {
  Fleet f;
  for (const long long t : {0LL, 1LL, 1LL, 3LL, 4LL}) f.on_status(status("m1", "X", t, t != 4));
  f.on_status(status("m1", "X", 0));  // a reset of learning: a new run, not a repeat
  const std::string t = text(f);
  const std::string x = "{machine_id=\"m1\",axis=\"X\"}";
  EXPECT_EQ(value(t, "akfilc_trial_statuses_total" + x), 5) << t;
  EXPECT_EQ(value(t, "akfilc_trial_status_repeats_total" + x), 1) << t;
  EXPECT_EQ(value(t, "akfilc_trial_status_gaps_total" + x), 1) << t;  // trial 2
  EXPECT_EQ(value(t, "akfilc_trials_learned_total" + x), 4) << t;     // not trial 4
  EXPECT_EQ(value(t, "akfilc_axis_trial" + x), 0) << t;
  EXPECT_EQ(value(t, "akfilc_axis_mae_meters" + x), 1e-4) << t;
  EXPECT_EQ(
      value(t, "akfilc_axis_predictor_info{machine_id=\"m1\",axis=\"X\",predictor=\"trend\"}"), 1)
      << t;
  EXPECT_NE(t.find("# TYPE akfilc_trial_statuses_total counter"), std::string::npos) << t;
}

TEST(Fleet, MarksAMachineDownWhenItsStateWriterGoesAndUpWhenItReturns) {
  Fleet f;
  f.on_state(state("m1", akfilc_dds_RUNNING));
  f.on_state(state("m2", akfilc_dds_IDLE));
  EXPECT_EQ(value(text(f), "akfilc_up{machine_id=\"m1\"}"), 1);
  f.on_state_gone("m1");
  f.on_state_gone("m1");  // a second notice of the same loss counts once
  std::string t = text(f);
  EXPECT_EQ(value(t, "akfilc_up{machine_id=\"m1\"}"), 0) << t;
  EXPECT_EQ(value(t, "akfilc_down_total{machine_id=\"m1\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_up{machine_id=\"m2\"}"), 1) << t;
  // The last state stays known while it is down.
  EXPECT_EQ(value(t, "akfilc_state{machine_id=\"m1\",state=\"Running\"}"), 1) << t;
  f.on_state(state("m1", akfilc_dds_IDLE));
  t = text(f);
  EXPECT_EQ(value(t, "akfilc_up{machine_id=\"m1\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_state{machine_id=\"m1\",state=\"Running\"}"), 0) << t;
  EXPECT_EQ(value(t, "akfilc_state{machine_id=\"m1\",state=\"Idle\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_exporter_machines"), 2) << t;
}

TEST(Fleet, ExportsTheFaultThetaLoopAndPersistenceFailures) {
  Fleet f;
  f.on_state(state("m1", akfilc_dds_FAULT, "following error"));
  akfilc_dds_TrialStatus s = status("m1", "Y", 2);
  double theta[] = {-0.93, 6.9e-4, 0.0};
  double std_[] = {0.01, 1e-5, 1e-6};
  s.theta = {3, 3, theta, false};
  s.theta_std = {3, 3, std_, false};
  f.on_status(s);
  akfilc_dds_LoopStats l{};
  l.machine_id = const_cast<char*>("m1");
  l.last_trial.wakeup_p99_us = 42.0;
  l.since_start.overruns = 3;
  l.service.rejected_refused = 2;
  l.persist_failures = 5;
  f.on_loop(l);
  const std::string t = text(f);
  EXPECT_EQ(value(t, "akfilc_fault{machine_id=\"m1\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_state{machine_id=\"m1\",state=\"Fault\"}"), 1) << t;
  EXPECT_NE(t.find("akfilc_fault_value{machine_id=\"m1\",reason=\"following error\""),
            std::string::npos)
      << t;
  EXPECT_EQ(value(t, "akfilc_axis_theta{machine_id=\"m1\",axis=\"Y\",index=\"1\"}"), 6.9e-4) << t;
  EXPECT_EQ(value(t, "akfilc_axis_theta_std{machine_id=\"m1\",axis=\"Y\",index=\"2\"}"), 1e-6) << t;
  EXPECT_EQ(value(t, "akfilc_loop_wakeup_p99_seconds{machine_id=\"m1\",window=\"last_trial\"}"),
            42e-6)
      << t;
  EXPECT_EQ(value(t, "akfilc_loop_overruns_total{machine_id=\"m1\"}"), 3) << t;
  EXPECT_EQ(value(t, "akfilc_dds_commands_total{machine_id=\"m1\",outcome=\"rejected_refused\"}"),
            2)
      << t;
  EXPECT_EQ(value(t, "akfilc_persist_failures_total{machine_id=\"m1\"}"), 5) << t;
}

TEST(Fleet, ExportsUnsavedLearningAndAHoldAtHome) {
  Fleet f;
  akfilc_dds_ControllerState s = state("m1", akfilc_dds_PAUSED);
  s.learning_unsaved = true;
  s.persist_hold = true;
  s.saved_next_trial = 7;
  s.persist_error = const_cast<char*>("No space left on device");  // not kept: the loan's
  f.on_state(s);
  f.on_state(state("m2", akfilc_dds_RUNNING));
  const std::string t = text(f);
  EXPECT_EQ(value(t, "akfilc_learning_unsaved{machine_id=\"m1\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_persist_hold{machine_id=\"m1\"}"), 1) << t;
  EXPECT_EQ(value(t, "akfilc_saved_next_trial{machine_id=\"m1\"}"), 7) << t;
  EXPECT_EQ(value(t, "akfilc_learning_unsaved{machine_id=\"m2\"}"), 0) << t;
  EXPECT_EQ(value(t, "akfilc_persist_hold{machine_id=\"m2\"}"), 0) << t;
}

TEST(Fleet, OnlyTheNamedMachineWithMachine) {
  Fleet f("m2");
  f.on_state(state("m1", akfilc_dds_IDLE));
  f.on_state(state("m2", akfilc_dds_IDLE));
  f.on_status(status("m1", "X", 0));
  const std::string t = text(f);
  EXPECT_EQ(t.find("machine_id=\"m1\""), std::string::npos) << t;
  EXPECT_EQ(value(t, "akfilc_up{machine_id=\"m2\"}"), 1) << t;
}

TEST(Fleet, KeepsNoMoreMachinesOrAxesThanItsBoundsAndCountsTheRest) {
  Fleet f;
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < Fleet::kMaxMachines + 3; ++i) ids.push_back("m" + std::to_string(i));
  for (const auto& id : ids) f.on_state(state(id.c_str(), akfilc_dds_IDLE));
  std::vector<std::string> axes;
  for (std::size_t i = 0; i < Fleet::kMaxAxesPerMachine + 2; ++i)
    axes.push_back("A" + std::to_string(i));
  for (const auto& a : axes) f.on_status(status("m0", a.c_str(), 0));
  f.on_status(status("m0", "A0", 1));  // a known axis still counts
  const std::string t = text(f);
  EXPECT_EQ(f.machines(), Fleet::kMaxMachines);
  EXPECT_EQ(value(t, "akfilc_exporter_dropped_samples_total"), 3 + 2) << t.substr(t.size() - 500);
  EXPECT_EQ(value(t, "akfilc_trial_statuses_total{machine_id=\"m0\",axis=\"A0\"}"), 2);
  EXPECT_TRUE(std::isnan(value(t, "akfilc_up{machine_id=\"m4096\"}")));
}

TEST(Fleet, LabelsAreValidUtf8WhateverAWriterSends) {
  EXPECT_EQ(valid_utf8("gantry-7"), "gantry-7");
  EXPECT_EQ(valid_utf8("Z\xC3\xBCrich"), "Z\xC3\xBCrich");
  EXPECT_EQ(valid_utf8("a\xFF"
                       "b"),
            "a\xEF\xBF\xBD"
            "b");
  EXPECT_EQ(valid_utf8("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");                  // overlong '/'
  EXPECT_EQ(valid_utf8("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(valid_utf8("x\xE2\x82"), "x\xEF\xBF\xBD\xEF\xBF\xBD");                // cut short
  EXPECT_EQ(valid_utf8(nullptr), "");
  Fleet f;
  f.on_state(state("bad\xFF", akfilc_dds_IDLE));
  EXPECT_EQ(value(text(f), "akfilc_up{machine_id=\"bad\xEF\xBF\xBD\"}"), 1);
}

}  // namespace
