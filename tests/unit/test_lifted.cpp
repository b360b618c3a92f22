#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <akfilc/lifted/arx_model.hpp>

using namespace akfilc;

namespace {
ArxModel first_order(double a, double b, double o = 0.0) {
  ArxModel m;
  m.a[0] = a;
  m.b[0] = b;
  m.set_offset(o);
  return m;
}
ArxModel second_order() {
  ArxModel m = ArxModel::from_transfer_function(
      TransferFunction({0.002, -0.001}, {1.0, -1.5, 0.56}), 0.003, 2, 2);
  return m;
}
}  // namespace

TEST(Lifted, FirstOrderImpulseAndFreeResponseMatchSpec4) {
  const ArxModel m = first_order(0.9324, 0.000691, 1e-4);
  const auto g = impulse_response(m, 20);
  for (int k = 1; k <= 20; ++k) EXPECT_NEAR(g(k - 1), std::pow(0.9324, k - 1) * 0.000691, 1e-18);
  const auto d = free_response(m, 0.02, 20);
  for (int k = 1; k <= 20; ++k)
    EXPECT_NEAR(d(k - 1), std::pow(0.9324, k) * 0.02 + 1e-4, 1e-15);  // a^k x0 + o
  EXPECT_NEAR(m.offset(), 1e-4, 1e-18);
}

TEST(Lifted, SimulationEqualsGuPlusD) {
  const ArxModel m = second_order();
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  Eigen::VectorXd u(60);
  for (auto& v : u) v = n(rng);
  const Eigen::MatrixXd G = lifted_matrix(m, 60);
  EXPECT_TRUE(G.isLowerTriangular());
  EXPECT_DOUBLE_EQ(G(0, 0), 0.002);  // g(1) = b_1
  const Eigen::VectorXd y = simulate(m, 0.01, u);
  EXPECT_LT((y - (G * u + free_response(m, 0.01, 60))).norm(), 1e-13);
  EXPECT_LT((apply_lifted(m, u) - G * u).norm(), 1e-14);
}

TEST(Lifted, LinearSolvesInvertGAndItsTranspose) {
  const ArxModel m = second_order();
  const Eigen::MatrixXd G = lifted_matrix(m, 40);
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(40, -1.0, 2.0);
  EXPECT_LT((G * solve_lifted(m, y) - y).norm(), 1e-9 * y.norm());
  EXPECT_LT((G.transpose() * solve_lifted_transpose(m, y) - y).norm(), 1e-9 * y.norm());
}

TEST(Lifted, OrdersAndStability) {
  EXPECT_THROW(
      ArxModel::from_transfer_function(TransferFunction({1.0, 1.0}, {1.0, -1.0, 0.2}), 0, 1, 1),
      std::invalid_argument);
  EXPECT_THROW(ArxModel::from_transfer_function(TransferFunction::first_order(1, 0.5), 0, 4, 1),
               std::invalid_argument);
  const ArxModel over =
      ArxModel::from_transfer_function(TransferFunction::first_order(1, 0.5), 0, 2, 1);
  EXPECT_EQ(over.na, 2);
  EXPECT_EQ(over.a[1], 0.0);
  EXPECT_TRUE(first_order(0.99, 1).is_stable());
  EXPECT_FALSE(first_order(1.0, 1).is_stable());
  EXPECT_FALSE(first_order(-1.2, 1).is_stable());
  double theta[3];
  first_order(0.9, 0.1, 0.5).to_theta(theta);
  EXPECT_NEAR(theta[2], 0.05, 1e-15);  // gamma = (1 - a) o
}
