#include <cmath>
#include <complex>
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <akfilc/learning/ilc_law.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/lifted/arx_model.hpp>

using namespace akfilc;

namespace {

// A random stable ARX(na, nb): poles drawn inside radius 0.95 (real, or complex pairs), and a
// numerator scaled so that the DC gain is about paper-like (0.01 .. 0.1).
ArxModel random_model(std::mt19937& rng, int na, int nb) {
  std::uniform_real_distribution<double> radius(0.0, 0.95);
  std::uniform_real_distribution<double> angle(0.0, M_PI);
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  // Build the denominator polynomial from poles.
  std::vector<std::complex<double>> poly{1.0};
  int placed = 0;
  while (placed < na) {
    std::vector<std::complex<double>> roots;
    if (na - placed >= 2 && coef(rng) > 0.0) {
      const auto p = std::polar(radius(rng), angle(rng));
      roots = {p, std::conj(p)};
    } else {
      roots = {std::complex<double>(coef(rng) * 0.95, 0.0)};
    }
    for (auto r : roots) {
      std::vector<std::complex<double>> next(poly.size() + 1, 0.0);
      for (std::size_t i = 0; i < poly.size(); ++i) {
        next[i] += poly[i];
        next[i + 1] -= r * poly[i];
      }
      poly = next;
      ++placed;
    }
  }
  ArxModel m;
  m.na = na;
  m.nb = nb;
  for (int j = 0; j < na; ++j) m.a[j] = -poly[j + 1].real();
  m.b[0] = 0.5 + std::abs(coef(rng));
  for (int j = 1; j < nb; ++j) m.b[j] = 0.5 * coef(rng);
  // Scale b to a DC gain magnitude in [0.01, 0.1].
  double sb = 0;
  for (int j = 0; j < nb; ++j) sb += m.b[j];
  const double dc = std::abs(sb / (1.0 - m.sum_a()));
  const double target = 0.01 + 0.09 * std::abs(coef(rng));
  for (int j = 0; j < nb; ++j) m.b[j] *= target / std::max(dc, 1e-3);
  return m;
}

Eigen::VectorXd random_error(std::mt19937& rng, int n) {
  std::normal_distribution<double> nd(0.0, 1e-3);
  Eigen::VectorXd e(n);
  for (auto& v : e) v = nd(rng);
  // plus a smooth part, like a tracking error
  for (int k = 0; k < n; ++k) e(k) += 0.01 * std::sin(2 * M_PI * k / n);
  return e;
}

double relative(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / b.norm();
}

}  // namespace

TEST(Solvers, RiccatiAgreesWithDenseOnRandomStableArx) {
  std::mt19937 rng(2025);
  const Weights w{1000.0, 1e-3};
  RiccatiSolver riccati;
  DenseSolver dense;
  int cases = 0;
  double worst = 0.0;
  for (int na = 1; na <= 3; ++na) {
    for (int nb = 1; nb <= 2; ++nb) {
      for (int rep = 0; rep < 10; ++rep) {
        const ArxModel m = random_model(rng, na, nb);
        ASSERT_TRUE(m.is_stable());
        const int n = 50 + 30 * rep;
        const Eigen::VectorXd e = random_error(rng, n);
        Eigen::VectorXd du_r, du_d;
        riccati.solve(m, w, e, du_r);
        dense.solve(m, w, e, du_d);
        const double rel = relative(du_r, du_d);
        worst = std::max(worst, rel);
        EXPECT_LT(rel, 1e-9) << "ARX(" << na << "," << nb << ") N=" << n;
        ++cases;
      }
    }
  }
  EXPECT_GE(cases, 50);
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(Solvers, RiccatiAgreesWithDenseOnPaperAxes) {
  RiccatiSolver riccati;
  DenseSolver dense;
  std::mt19937 rng(7);
  for (const auto& [a, b] : {std::pair{0.9324, 0.000691}, std::pair{0.9608, 0.000980}}) {
    for (const Weights w : {Weights{1000, 1e-3}, Weights{1, 1e-3}, Weights{1e5, 1e-6}}) {
      ArxModel m;
      m.a[0] = a;
      m.b[0] = b;
      const Eigen::VectorXd e = random_error(rng, 200);
      Eigen::VectorXd du_r, du_d;
      riccati.solve(m, w, e, du_r);
      dense.solve(m, w, e, du_d);
      EXPECT_LT(relative(du_r, du_d), 1e-9) << "a=" << a << " q=" << w.q;
    }
  }
}

TEST(Solvers, DenseIsTheMinimiser) {
  // The gradient of ||e - G du||_Q^2 + ||du||_R^2 vanishes at the solution.
  ArxModel m;
  m.a[0] = 0.9;
  m.b[0] = 0.01;
  std::mt19937 rng(1);
  const Eigen::VectorXd e = random_error(rng, 80);
  const Weights w{100, 1e-2};
  Eigen::VectorXd du;
  DenseSolver().solve(m, w, e, du);
  const Eigen::MatrixXd G = lifted_matrix(m, 80);
  const Eigen::VectorXd grad = -w.q * G.transpose() * (e - G * du) + w.rho * du;
  EXPECT_LT(grad.norm(), 1e-10 * (w.q * G.transpose() * e).norm());
}

TEST(IlcLaw, IncrementalFormEqualsTheDirectArgminWithAnExactModel) {
  // Spec section 6: if the model is exact, u_{i+1} = argmin ||r - G_{i+1} u - d_{i+1}||_Q^2 +
  // ||u - u_i||_R^2, whatever G_i and G_{i+1} are.
  std::mt19937 rng(5);
  const int n = 120;
  const double x0 = 0.02;
  for (int rep = 0; rep < 6; ++rep) {
    const ArxModel gi = random_model(rng, 1 + rep % 2, 1 + rep % 2);
    ArxModel gn = gi;  // the next trial's plant: changed gain, pole and offset
    for (int j = 0; j < gn.nb; ++j) gn.b[j] *= 0.97;
    gn.a[0] *= 0.99;
    ArxModel gi_o = gi;
    gi_o.set_offset(1e-4);
    ArxModel gn_o = gn;
    gn_o.set_offset(1.5e-4);
    if (!gn_o.is_stable()) continue;
    Eigen::VectorXd r(n), u_i(n);
    for (int k = 0; k < n; ++k) {
      r(k) = 0.2 * std::sin(2 * M_PI * (k + 1) / n);
      u_i(k) = std::cos(3.0 * k / n);
    }
    const Eigen::VectorXd e_i = r - simulate(gi_o, x0, u_i);  // exact model: noise-free trial
    for (SolverKind kind : {SolverKind::riccati, SolverKind::dense}) {
      const Weights w{1000, 1e-3};
      IlcLaw law(w, kind);
      const Eigen::VectorXd u_next = law.update(gi_o, gn_o, x0, u_i, e_i);
      const Eigen::MatrixXd G = lifted_matrix(gn_o, n);
      const Eigen::MatrixXd M = w.rho * Eigen::MatrixXd::Identity(n, n) + w.q * G.transpose() * G;
      const Eigen::VectorXd direct =
          M.llt().solve(w.rho * u_i + w.q * G.transpose() * (r - free_response(gn_o, x0, n)));
      EXPECT_LT(relative(u_next, direct), 1e-9) << to_string(kind) << " rep " << rep;
    }
  }
}

TEST(IlcLaw, WithOneModelItIsNormOptimalIlc) {
  // u_{i+1} = u_i + (R + G^T Q G)^-1 G^T Q e_i
  ArxModel m;
  m.a[0] = 0.9608;
  m.b[0] = 0.00098;
  const int n = 100;
  Eigen::VectorXd u = Eigen::VectorXd::Constant(n, 0.3);
  Eigen::VectorXd e = Eigen::VectorXd::LinSpaced(n, 0.0, 1e-3);
  IlcLaw law({1000, 1e-3}, SolverKind::riccati);
  const Eigen::VectorXd next = law.update(m, m, 0.02, u, e);
  const Eigen::MatrixXd G = lifted_matrix(m, n);
  const Eigen::MatrixXd M = 1e-3 * Eigen::MatrixXd::Identity(n, n) + 1000 * G.transpose() * G;
  const Eigen::VectorXd expected = u + M.llt().solve(1000 * G.transpose() * e);
  EXPECT_LT(relative(next, expected), 1e-9);
}

TEST(IlcLaw, TheResponseTrendPlansWithTheLatestModelForTheExtrapolatedResponse) {
  // A plant whose gain and offset change by the same step every trial: G_{i+1} u = 2 G_i u -
  // G_{i-1} u exactly (first order, fixed pole), so the forecast is the next plant's response,
  // and du = (R + G_i^T Q G_i)^-1 G_i^T Q (e_i - (G_i - G_{i-1}) u_i).
  ArxModel prev, cur, next;
  for (ArxModel* m : {&prev, &cur, &next}) m->a[0] = 0.9608;
  prev.b[0] = 0.00100;
  cur.b[0] = 0.00099;
  next.b[0] = 0.00098;
  prev.set_offset(0.0);
  cur.set_offset(50e-6);
  next.set_offset(100e-6);
  const int n = 120;
  const double x0 = 0.01;
  Eigen::VectorXd u(n);
  for (int k = 0; k < n; ++k) u(k) = 2.0 + std::sin(0.1 * k);
  const Eigen::VectorXd e = Eigen::VectorXd::LinSpaced(n, 0.0, 1e-4);
  const Forecast f{cur, prev, 1.0};
  EXPECT_LT(relative(forecast_response(f, x0, u), simulate(next, x0, u)), 1e-9);
  IlcLaw law({1000, 1e-3}, SolverKind::riccati);
  const Eigen::VectorXd planned = law.update(cur, f, x0, u, e);
  const Eigen::VectorXd e_tilde = e - (simulate(cur, x0, u) - simulate(prev, x0, u));
  EXPECT_LT(relative(law.corrected_error(), e_tilde), 1e-9);
  const Eigen::MatrixXd G = lifted_matrix(cur, n);
  const Eigen::MatrixXd M = 1e-3 * Eigen::MatrixXd::Identity(n, n) + 1000 * G.transpose() * G;
  EXPECT_LT(relative(planned, u + M.llt().solve(1000 * G.transpose() * e_tilde)), 1e-9);
}
