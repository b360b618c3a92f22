// The hand-off between the loop and the learner (src/daemon/trial_handoff.hpp): a slot belongs
// to one side at a time, the loop never waits, and the learner waits only as long as it asks.
#include "trial_handoff.hpp"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

using namespace akfilc::daemon;
using namespace std::chrono_literals;

TEST(TrialHandoff, TheLoopTakesOnlyWhatTheLearnerGaveForThatTrial) {
  TrialHandoff h(2, 10);
  EXPECT_EQ(h.loop_take(0), nullptr);  // nothing given yet
  TrialSlot& s0 = h.slot_of(0);
  ASSERT_EQ(s0.axes.size(), 2U);
  EXPECT_EQ(s0.axes[1].y.size(), 11);
  EXPECT_EQ(s0.axes[1].applied.size(), 10);
  h.learner_give(s0, 0);
  EXPECT_EQ(h.loop_take(1), nullptr);  // another trial's slot
  EXPECT_EQ(h.loop_take(2), nullptr);  // the same slot, but planned for trial 0
  EXPECT_EQ(h.loop_take(0), &s0);
  EXPECT_EQ(h.loop_take(0), &s0);  // taking is looking: it stays the loop's until given
}

TEST(TrialHandoff, TheLearnerTakesAFinishedTrialAndWaitsNoLongerThanAsked) {
  TrialHandoff h(1, 4);
  TrialSlot& s0 = h.slot_of(0);
  h.learner_give(s0, 0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(h.learner_take(0, 20ms), nullptr);  // the loop still has it
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 20ms);
  TrialSlot* mine = h.loop_take(0);
  ASSERT_NE(mine, nullptr);
  h.loop_give(*mine);
  EXPECT_EQ(h.loop_take(0), nullptr);  // the learner's now
  EXPECT_EQ(h.learner_take(0, 1s), &s0);
  // The learner writes trial 1 into the other slot and gives it.
  TrialSlot& s1 = h.slot_of(1);
  EXPECT_NE(&s1, &s0);
  h.learner_give(s1, 1);
  EXPECT_EQ(h.loop_take(1), &s1);
}

TEST(TrialHandoff, AGiveWakesALearnerThatIsWaiting) {
  TrialHandoff h(1, 4);
  h.learner_give(h.slot_of(0), 0);
  TrialSlot* got = nullptr;
  std::thread learner([&] { got = h.learner_take(0, 10s); });
  std::this_thread::sleep_for(10ms);
  h.loop_give(*h.loop_take(0));
  learner.join();
  EXPECT_EQ(got, &h.slot_of(0));
}

TEST(TrialHandoff, TheLoopsEndWakesTheLearnerWithNothing) {
  TrialHandoff h(1, 4);
  h.learner_give(h.slot_of(0), 0);
  TrialSlot* got = &h.slot_of(1);
  std::thread learner([&] { got = h.learner_take(0, 10s); });
  h.loop_ended();
  learner.join();
  EXPECT_EQ(got, nullptr);
}
