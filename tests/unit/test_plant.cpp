#include <cmath>

#include <gtest/gtest.h>

#include <akfilc/plant/plant.hpp>
#include <akfilc/plant/transfer_function.hpp>

using namespace akfilc;

TEST(TransferFunction, FirstOrderArxForm) {
  const auto tf = TransferFunction::first_order(0.000691, 0.9324);
  ASSERT_EQ(tf.order(), 1);
  EXPECT_DOUBLE_EQ(tf.a()[0], 0.9324);
  EXPECT_DOUBLE_EQ(tf.b()[0], 0.000691);
  EXPECT_TRUE(tf.is_stable());
  EXPECT_NEAR(tf.dc_gain(), 0.000691 / (1 - 0.9324), 1e-15);
}

TEST(TransferFunction, NormalisesAndFindsPoles) {
  // 2 (z - 0.5)(z - 0.8) = 2 z^2 - 2.6 z + 0.8, numerator 2 z + 1 -> b = (1, 0.5)
  const TransferFunction tf({2.0, 1.0}, {2.0, -2.6, 0.8});
  EXPECT_NEAR(tf.a()[0], 1.3, 1e-15);
  EXPECT_NEAR(tf.a()[1], -0.4, 1e-15);
  EXPECT_NEAR(tf.b()[0], 1.0, 1e-15);
  EXPECT_NEAR(tf.spectral_radius(), 0.8, 1e-12);
  EXPECT_TRUE(tf.is_stable());
  EXPECT_FALSE(TransferFunction({1.0}, {1.0, -1.01}).is_stable());
}

TEST(TransferFunction, RejectsWhatIsNotRelativeDegreeOne) {
  EXPECT_THROW(TransferFunction({1.0, 2.0}, {1.0, 0.5}),
               std::invalid_argument);  // proper, not strictly
  EXPECT_THROW(TransferFunction({1.0}, {1.0, 0.5, 0.1}), std::invalid_argument);  // degree 2
  EXPECT_THROW(TransferFunction({1.0}, {0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(TransferFunction({0.0}, {1.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(TransferFunction({NAN}, {1.0, 0.5}), std::invalid_argument);
}

TEST(Plant, NoiseFreeFirstOrderFollowsTheDifferenceEquation) {
  AxisPlantConfig c = paper_axis(1, false);  // Y: x0 = 0.02
  c.noise = {};
  AxisPlant p(c, 7, 1);
  const PlantSample s0 = p.begin_trial(0);
  EXPECT_DOUBLE_EQ(s0.measured, 0.02);
  double x = 0.02;
  for (int k = 0; k < 50; ++k) {
    const double u = std::sin(0.1 * k);
    x = 0.9608 * x + 0.000980 * u;
    EXPECT_NEAR(p.step(u).measured, x, 1e-15);
  }
}

TEST(Plant, ActuatorLagAndDelayShapeWhatTheMechanicsReceive) {
  // ua(k) = c ua(k-1) + (1 - c) u(k), then d samples late (spec section 9's robustness cases).
  AxisPlantConfig c = paper_axis(1, false);
  c.noise = {};
  c.actuator_lag = 0.6;
  c.delay = 1;
  AxisPlant p(c, 7, 1);
  p.begin_trial(3);
  double x = 0.02;
  double ua = 0.0;  // ua(k-1) at the top of step k: what the one-sample delay hands on
  for (int k = 0; k < 40; ++k) {
    const double u = k < 20 ? 1.0 : -0.5;
    x = 0.9608 * x + 0.000980 * ua;
    ua = 0.6 * ua + 0.4 * u;
    EXPECT_NEAR(p.step(u).measured, x, 1e-15) << k;
  }
}

TEST(Plant, VariationFollowsTheSpecFormulas) {
  AxisPlant p(paper_axis(0, true), 1, 0);
  for (int i : {0, 1, 10, 37}) {
    const auto t = p.parameters(i);
    EXPECT_NEAR(t.b[0], 0.000691 * (1 - 0.01 * i), 1e-15);
    EXPECT_NEAR(t.a[0], 0.9324 * (1 + 0.01 * std::sin(2 * M_PI * i / 50)), 1e-15);
    EXPECT_NEAR(t.offset, 50e-6 * i, 1e-15);
  }
}

TEST(Plant, MeasuredIsOffsetNoisyAndQuantisedTrueIsNot) {
  AxisPlantConfig c = paper_axis(0, true);
  AxisPlant p(c, 3, 0);
  p.begin_trial(20);  // offset 1 mm
  double sum_diff = 0.0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const PlantSample s = p.step(1.0);
    const double steps = s.measured / 1e-6;
    EXPECT_NEAR(steps, std::round(steps), 1e-6) << "measured output is not on the encoder grid";
    sum_diff += s.measured - s.position;
  }
  EXPECT_NEAR(sum_diff / n, 1e-3, 2e-6);  // the sensor drift, on average
}

TEST(Plant, EachTrialHasItsOwnReproducibleNoiseStream) {
  AxisPlant a(paper_axis(0, false), 11, 0);
  AxisPlant b(paper_axis(0, false), 11, 0);
  // b runs other trials first: trial 5 must still be the same.
  b.begin_trial(2);
  for (int k = 0; k < 30; ++k) b.step(0.5);
  a.begin_trial(5);
  b.begin_trial(5);
  for (int k = 0; k < 100; ++k) {
    const double u = 0.01 * k;
    EXPECT_EQ(a.step(u).measured, b.step(u).measured);
  }
  AxisPlant c(paper_axis(0, false), 12, 0);
  c.begin_trial(5);
  a.begin_trial(5);
  int same = 0;
  for (int k = 0; k < 100; ++k) same += a.step(0.0).measured == c.step(0.0).measured ? 1 : 0;
  EXPECT_LT(same, 50) << "another seed must give other noise";
}

TEST(Plant, SecondOrderPlantAndRandomWalk) {
  AxisPlantConfig c;
  c.tf = TransferFunction({0.001, 0.0005}, {1.0, -1.5, 0.56});  // poles 0.7, 0.8
  c.variation.rw_b = 0.01;
  c.noise = {};
  AxisPlant p(c, 5, 0);
  const auto t0 = p.parameters(0);
  const auto t9 = p.parameters(9);
  EXPECT_DOUBLE_EQ(t0.gain_factor, 1.0);
  EXPECT_NE(t9.gain_factor, 1.0);
  EXPECT_EQ(p.parameters(9).gain_factor, t9.gain_factor);  // deterministic
  p.begin_trial(0);
  double y1 = 0, y2 = 0, u1 = 0;
  for (int k = 0; k < 40; ++k) {
    const double u = k % 7 == 0 ? 1.0 : 0.0;
    const double y = 1.5 * y1 - 0.56 * y2 + 0.001 * u + 0.0005 * u1;
    EXPECT_NEAR(p.step(u).measured, y, 1e-15);
    y2 = y1;
    y1 = y;
    u1 = u;
  }
}

TEST(Plant, TheNextTrialAsKnownNowHasItsTrendButNotItsRandomStep) {
  // oracle-causal's yardstick: trial 10's plant with the random walks as of trial 9.
  AxisPlantConfig c;
  c.variation.wear = 0.01;
  c.variation.drift = 5e-5;
  c.noise = {};
  AxisPlant steady(c, 5, 0);
  EXPECT_EQ(steady.parameters(10, 9).gain_factor, steady.parameters(10).gain_factor);
  EXPECT_EQ(steady.parameters(10, 9).offset, steady.parameters(10).offset);
  c.variation.rw_b = 0.01;
  c.variation.rw_offset = 1e-5;
  AxisPlant walking(c, 5, 0);
  const auto known = walking.parameters(10, 9);
  const auto now = walking.parameters(9);
  const auto next = walking.parameters(10);
  // Wear and drift from trial 9 to 10, the walk where trial 9 left it.
  EXPECT_NEAR(known.gain_factor, now.gain_factor * 0.90 / 0.91, 1e-15);
  EXPECT_NEAR(known.offset, now.offset + 5e-5, 1e-15);
  EXPECT_NE(known.gain_factor, next.gain_factor);  // trial 10's own step is still to come
}
