// The structure check (estimation/structure_check.hpp): data of the model's structure pass with
// their sensor noise, whatever its order; a delay, an actuator lag or a resonance the model lacks
// fail it; and it declines to judge a trial it cannot.
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "open_loop_trial.hpp"
#include <akfilc/estimation/structure_check.hpp>

using namespace akfilc;
using akfilc::test::open_loop_trial;
using akfilc::test::Unmodelled;

namespace {

constexpr double kLimit = 0.3;  // the default structure_limit

ArxModel first_order() {  // the paper's X
  return ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1,
                                          1);
}

ArxModel second_order() {  // config/scenarios/second-order.yaml, axis X
  return ArxModel::from_transfer_function(
      TransferFunction({1.6e-4, 1.164e-4}, {1.0, -1.5324, 0.55944}), 0.0, 2, 2);
}

StructureVerdict judge(const ArxModel& plant, int na, int nb, unsigned seed, Unmodelled extra = {},
                       double noise = 5e-6) {
  const auto t = open_loop_trial(plant, 20.0, noise, seed, extra);
  return check_structure(t.y, t.u, nullptr, na, nb, 5, kLimit);
}

}  // namespace

TEST(StructureCheck, DataOfTheModelsStructurePassWithTheirSensorNoise) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const StructureVerdict v1 = judge(first_order(), 1, 1, seed);
    EXPECT_TRUE(v1.checked);
    EXPECT_TRUE(v1.adequate) << "first order, seed " << seed << ": " << v1.excess;
    EXPECT_GT(v1.samples, 190);
    const StructureVerdict v2 = judge(second_order(), 2, 2, seed);
    EXPECT_TRUE(v2.adequate) << "second order, seed " << seed << ": " << v2.excess;
  }
  // A noise-free plant of the structure is fitted exactly.
  const StructureVerdict exact = judge(first_order(), 1, 1, 1, {}, 0.0);
  EXPECT_TRUE(exact.checked);
  EXPECT_TRUE(exact.adequate);
}

TEST(StructureCheck, ADelayALagOrMissingPolesFailIt) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const StructureVerdict delay = judge(first_order(), 1, 1, seed, {1, 0.0});
    EXPECT_FALSE(delay.adequate) << "delay, seed " << seed << ": " << delay.excess;
    EXPECT_GT(delay.excess, kLimit);
    EXPECT_GE(delay.lag, 1);
    const StructureVerdict lag = judge(first_order(), 1, 1, seed, {0, 0.6});
    EXPECT_FALSE(lag.adequate) << "lag, seed " << seed << ": " << lag.excess;
    // A second-order axis under a first-order model.
    const StructureVerdict order = judge(second_order(), 1, 1, seed);
    EXPECT_FALSE(order.adequate) << "order, seed " << seed << ": " << order.excess;
  }
  // The same second-order data pass under the model that has both poles.
  EXPECT_TRUE(judge(second_order(), 2, 2, 1).adequate);
}

TEST(StructureCheck, DeclinesATrialItCannotJudge) {
  auto t = open_loop_trial(first_order(), 20.0, 5e-6, 1, {0, 0.6});
  // Trial 0's input is zero: nothing to judge by.
  EXPECT_FALSE(check_structure(t.y, Eigen::VectorXd::Zero(200), nullptr, 1, 1, 5, kLimit).checked);
  // Most samples lost.
  std::vector<std::uint8_t> valid(201, 0);
  for (int k = 0; k < 40; ++k) valid[static_cast<std::size_t>(k)] = 1;
  EXPECT_FALSE(check_structure(t.y, t.u, valid.data(), 1, 1, 5, kLimit).checked);
  // A value no sensor gives, not marked lost: not judged (rather than passed).
  auto broken = t;
  broken.y(120) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(check_structure(broken.y, broken.u, nullptr, 1, 1, 5, kLimit).checked);
  // Sizes that do not match.
  EXPECT_FALSE(check_structure(t.y.head(100), t.u, nullptr, 1, 1, 5, kLimit).checked);
  // A few lost samples are left out, and the lag is still found.
  for (std::size_t k = 0; k < valid.size(); ++k) valid[k] = k % 37 == 20 ? 0 : 1;
  const StructureVerdict v = check_structure(t.y, t.u, valid.data(), 1, 1, 5, kLimit);
  EXPECT_TRUE(v.checked);
  EXPECT_FALSE(v.adequate);
  EXPECT_LT(v.samples, 190);
}
