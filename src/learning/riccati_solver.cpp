#include <Eigen/Core>

#include <akfilc/learning/solver.hpp>

namespace akfilc {

namespace {

// The recursion for a fixed state dimension NX, so that every matrix is a fixed-size Eigen type
// and the O(N) loop has no allocation and no dynamic-size overhead.
template <int NX>
void riccati(const ArxModel& m, const Weights& w, const Eigen::VectorXd& e, Eigen::VectorXd& du,
             std::vector<double>& work) {
  using Vec = Eigen::Matrix<double, NX, 1>;
  using Mat = Eigen::Matrix<double, NX, NX>;
  const Eigen::Index N = e.size();
  // Observer canonical form; C = e_1.
  Mat A = Mat::Zero();
  Vec B = Vec::Zero();
  for (int j = 0; j < NX; ++j) {
    A(j, 0) = j < m.na ? m.a[j] : 0.0;
    if (j + 1 < NX) A(j, j + 1) = 1.0;
    B(j) = j < m.nb ? m.b[j] : 0.0;
  }
  // Per step t: F(t) (NX), M(t) (1), xi(t+1) (NX).
  constexpr int kStride = 2 * NX + 1;
  const auto need = static_cast<std::size_t>(N) * kStride;
  if (work.size() < need) work.resize(need);

  Mat K = Mat::Zero();
  K(0, 0) = w.q;  // K(N) = C^T Q C
  Vec xi = Vec::Zero();
  xi(0) = w.q * e(N - 1);  // xi(N) = C^T Q e~(N)
  for (Eigen::Index t = N - 1; t >= 0; --t) {
    double* slot = work.data() + t * kStride;
    const Vec KB = K * B;
    const double Mt = 1.0 / (w.rho + B.dot(KB));
    const Eigen::Matrix<double, 1, NX> F = Mt * (KB.transpose() * A);
    Eigen::Map<Vec>{slot} = F.transpose();
    slot[NX] = Mt;
    Eigen::Map<Vec>{slot + NX + 1} = xi;  // xi(t+1)
    if (t == 0) break;
    const Mat Acl = A - B * F;
    // K(t) = C^T Q C + A^T K (A - B F), written as A^T K A - M (A^T K B)(A^T K B)^T so that it
    // stays symmetric in floating point.
    const Vec AtKB = A.transpose() * KB;
    K = A.transpose() * K * A - Mt * AtKB * AtKB.transpose();
    K(0, 0) += w.q;
    xi = Acl.transpose() * xi;
    xi(0) += w.q * e(t - 1);  // e~(t) is element t - 1
  }
  du.resize(N);
  Vec x = Vec::Zero();
  for (Eigen::Index t = 0; t < N; ++t) {
    const double* slot = work.data() + t * kStride;
    const Eigen::Map<const Vec> F(slot);
    const Eigen::Map<const Vec> xin(slot + NX + 1);
    const double d = -F.dot(x) + slot[NX] * B.dot(xin);
    du(t) = d;
    x = A * x + B * d;
  }
}

}  // namespace

void RiccatiSolver::solve(const ArxModel& model, const Weights& w, const Eigen::VectorXd& e_tilde,
                          Eigen::VectorXd& du) {
  if (e_tilde.size() == 0) {
    du.resize(0);
    return;
  }
  switch (model.state_dimension()) {
    case 1:
      riccati<1>(model, w, e_tilde, du, work_);
      break;
    case 2:
      riccati<2>(model, w, e_tilde, du, work_);
      break;
    default:
      riccati<3>(model, w, e_tilde, du, work_);
      break;
  }
}

}  // namespace akfilc
