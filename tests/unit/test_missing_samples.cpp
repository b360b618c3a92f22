// bridge_invalid_samples (learning/missing_samples.hpp): the tracking error at lost or rejected
// samples, bridged from the valid ones; and why: a zeroed sample makes the ILC law spike.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/missing_samples.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {
Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd e(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) e(i++) = x;
  return e;
}
}  // namespace

TEST(BridgeInvalidSamples, AGapIsTheStraightLineBetweenItsValidNeighbours) {
  Eigen::VectorXd e = vec({1.0, 99.0, 99.0, 99.0, 5.0, 6.0});
  const std::vector<std::uint8_t> valid{1, 0, 0, 0, 1, 1};
  EXPECT_EQ(bridge_invalid_samples(e, valid.data()), 3);
  EXPECT_TRUE(e.isApprox(vec({1.0, 2.0, 3.0, 4.0, 5.0, 6.0}))) << e.transpose();
}

TEST(BridgeInvalidSamples, BeforeTheFirstAndAfterTheLastValidSampleTheNearestIsHeld) {
  Eigen::VectorXd e = vec({9.0, 9.0, 2.0, 3.0, 9.0});
  const std::vector<std::uint8_t> valid{0, 0, 1, 1, 0};
  EXPECT_EQ(bridge_invalid_samples(e, valid.data()), 3);
  EXPECT_TRUE(e.isApprox(vec({2.0, 2.0, 2.0, 3.0, 3.0}))) << e.transpose();
}

TEST(BridgeInvalidSamples, AllValidIsUnchangedAndNoneValidIsZero) {
  Eigen::VectorXd e = vec({1.0, -2.0, 3.0});
  const std::vector<std::uint8_t> all{1, 1, 1};
  EXPECT_EQ(bridge_invalid_samples(e, all.data()), 0);
  EXPECT_TRUE(e.isApprox(vec({1.0, -2.0, 3.0})));
  const std::vector<std::uint8_t> none{0, 0, 0};
  EXPECT_EQ(bridge_invalid_samples(e, none.data()), 3);
  EXPECT_TRUE(e.isZero());
}

// The reason for the bridge, on the paper's X axis: trial 0's error (u_0 = 0, so e = r) with
// sample 72 lost. Zeroing it makes the next input change by tens of units around k = 72; the
// bridged error gives (nearly) the update of the error without the loss.
TEST(BridgeInvalidSamples, AZeroedSampleMakesTheIlcUpdateSpikeAndTheBridgeDoesNot) {
  const Scenario s = builtin_scenario("paper");
  const auto& ax = s.axes[0];
  const Eigen::VectorXd r = s.reference.tracked(0);
  const Eigen::VectorXd full = r;  // trial 0: y stays at the home position 0
  auto next_input = [&](const Eigen::VectorXd& e) {
    AxisLearner l(ax.nominal, ax.plant.x0, r, {});
    (void)l.learn(e, std::nullopt);
    return Eigen::VectorXd(l.input());
  };
  const Eigen::VectorXd u_full = next_input(full);
  std::vector<std::uint8_t> valid(static_cast<std::size_t>(r.size()), 1);
  valid[72] = 0;
  Eigen::VectorXd zeroed = full;
  zeroed(72) = 0.0;
  Eigen::VectorXd bridged = full;
  bridged(72) = -1e9;  // whatever was recorded there
  ASSERT_EQ(bridge_invalid_samples(bridged, valid.data()), 1);
  const double spike = (next_input(zeroed) - u_full).cwiseAbs().maxCoeff();
  const double bridge = (next_input(bridged) - u_full).cwiseAbs().maxCoeff();
  std::printf("max |u change| from one lost sample: zeroed %.3g, bridged %.3g (max |u| %.3g)\n",
              spike, bridge, u_full.cwiseAbs().maxCoeff());
  EXPECT_GT(spike, 10.0 * bridge);
  EXPECT_LT(bridge, 0.05 * u_full.cwiseAbs().maxCoeff());
}
