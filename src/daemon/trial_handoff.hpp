#pragma once
// The hand-off between the loop and the learner: two trial slots whose ownership moves by an
// atomic flag (release/acquire) and a semaphore post. The loop fills slot i%2 during trial i and
// gives it to the learner at the end; the learner, which then owns both slots, writes trial
// i+1's input into slot (i+1)%2 and gives that one to the loop. The loop's verbs never block;
// everything in a slot is allocated before the loop starts.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <semaphore>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/filter_snapshot.hpp>
#include <akfilc/learning/within_trial.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc::daemon {

struct AxisSlot {
  Eigen::VectorXd input;            ///< u_i, from the learner (N)
  ArxModel prior;                   ///< the model the filter starts the trial from
  CorrectionPlan plan;              ///< the within-trial correction's, from the learner
  CorrectionReport correction;      ///< what it did, from the loop
  Eigen::VectorXd applied;          ///< the clamped u actually sent (N)
  Eigen::VectorXd y;                ///< measured, k = 0..N
  Eigen::VectorXd yf;               ///< filtered, k = 0..N
  std::vector<std::uint8_t> valid;  ///< k = 0..N
  FilterSnapshot filter_end;        ///< the filters at the end of the trial
  std::uint32_t bad = 0;            ///< samples missing or rejected
  std::uint32_t saturated = 0;      ///< inputs clamped
};

struct TrialSlot {
  std::int64_t trial = 0;
  bool learnable = true;
  bool reset = false;  ///< handed to the learner to reset learning, not to learn
  std::int64_t end_realtime_ns = 0;
  std::uint64_t overruns = 0;
  std::vector<AxisSlot> axes;
};

class TrialHandoff {
 public:
  TrialHandoff(std::size_t axes, int samples);

  // The loop's verbs (never block).
  /// The slot holding `trial`'s input once the learner has given it, else nullptr.
  TrialSlot* loop_take(std::int64_t trial) noexcept;
  /// Gives a finished trial (or a reset request) to the learner.
  void loop_give(TrialSlot& slot) noexcept;
  /// The loop has ended: wakes a learner waiting for a slot.
  void loop_ended() noexcept { handed_.release(); }

  // The learner's verbs.
  /// Waits up to `wait` for the loop to give `trial`'s slot; nullptr if it has not.
  TrialSlot* learner_take(std::int64_t trial, std::chrono::milliseconds wait);
  /// Gives the loop the slot of `trial`, whose input the learner has written.
  void learner_give(TrialSlot& slot, std::int64_t trial) noexcept;
  /// The slot `trial` runs in; only for the side that owns it.
  TrialSlot& slot_of(std::int64_t trial) noexcept {
    return slots_[static_cast<std::size_t>(trial & 1)].slot;
  }

 private:
  enum Owner : int { learner = 0, loop = 1 };
  struct Owned {
    std::atomic<int> owner{learner};
    TrialSlot slot;
  };
  Owned& owned(std::int64_t trial) noexcept { return slots_[static_cast<std::size_t>(trial & 1)]; }
  Owned& owned(TrialSlot& slot) noexcept {
    return &slot == &slots_[0].slot ? slots_[0] : slots_[1];
  }

  std::array<Owned, 2> slots_;
  std::counting_semaphore<4> handed_{0};
};

}  // namespace akfilc::daemon
