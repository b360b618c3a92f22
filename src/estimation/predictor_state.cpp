#include <stdexcept>

#include <akfilc/estimation/predictor.hpp>

namespace akfilc {

namespace {
void put_model(std::vector<double>& out, const ArxModel& m) {
  double t[kMaxParams];
  m.to_theta(t);
  out.insert(out.end(), t, t + m.parameter_count());
}
ArxModel get_model(const ArxModel& shape, const double*& in) {
  ArxModel m = ArxModel::from_theta(shape.na, shape.nb, in);
  in += shape.parameter_count();
  return m;
}
constexpr std::size_t kHead = 5;
constexpr int kFirstCandidates = 4;  ///< the candidates of the layout's middle part
}  // namespace

// Layout: observations, scored, guarded, weight_sum, choice, current theta, prediction theta,
// then per quantity x (2) and P (4), then for the first four candidates its score and its model's
// theta, the last trial's signals, and last the response trend: its score, its model's theta and
// the previous estimate's theta. A state without that tail (written before the response trend)
// loads with the response trend starting from hold's score.
std::vector<double> Predictor::export_state() const {
  std::vector<double> out{static_cast<double>(observations_), static_cast<double>(scored_),
                          static_cast<double>(guarded_), weight_sum_, static_cast<double>(choice_)};
  put_model(out, current_);
  put_model(out, prediction_);
  for (int j = 0; j < kQuantities; ++j) {
    out.insert(out.end(), {x_[j](0), x_[j](1), P_[j](0, 0), P_[j](0, 1), P_[j](1, 0), P_[j](1, 1)});
  }
  for (int c = 0; c < kFirstCandidates; ++c) {
    out.push_back(j_[c]);
    put_model(out, candidates_[c]);
  }
  // The last trial's signals (the next score needs them): N, u, y, valid (all 1 when none).
  out.push_back(static_cast<double>(prev_u_.size()));
  if (prev_u_.size() > 0) {
    out.insert(out.end(), prev_u_.data(), prev_u_.data() + prev_u_.size());
    out.insert(out.end(), prev_y_.data(), prev_y_.data() + prev_y_.size());
    for (Eigen::Index k = 0; k < prev_y_.size(); ++k)
      out.push_back(prev_valid_.empty() ? 1.0 : prev_valid_[static_cast<std::size_t>(k)]);
  }
  for (int c = kFirstCandidates; c < kCandidates; ++c) {
    out.push_back(j_[c]);
    put_model(out, candidates_[c]);
  }
  put_model(out, previous_);
  return out;
}

void Predictor::import_state(const std::vector<double>& s) {
  const auto nth = static_cast<std::size_t>(nominal_.parameter_count());
  const std::size_t fixed = kHead + 2 * nth + 6U * static_cast<std::size_t>(kQuantities) +
                            kFirstCandidates * (1 + nth) + 1;
  const double n_prev = s.size() >= fixed ? s[fixed - 1] : 0.0;
  if (!(n_prev >= 0 && n_prev < 1e8) || static_cast<double>(static_cast<long>(n_prev)) != n_prev) {
    throw std::invalid_argument("predictor state: " + std::to_string(n_prev) +
                                " is not a sample count");
  }
  const auto N = static_cast<std::size_t>(n_prev);
  const std::size_t before_tail = fixed + (N > 0 ? 3 * N + 2 : 0);
  const std::size_t need = before_tail + (kCandidates - kFirstCandidates) * (1 + nth) + nth;
  if (s.size() != need && s.size() != before_tail) {
    throw std::invalid_argument("predictor state has " + std::to_string(s.size()) +
                                " values, expected " + std::to_string(need));
  }
  const double choice = s[4];
  if (!(choice >= 0 && choice < kCandidates) || static_cast<int>(choice) != choice) {
    throw std::invalid_argument("predictor state: candidate " + std::to_string(choice) +
                                " out of range");
  }
  const double* in = s.data();
  observations_ = static_cast<int>(in[0]);
  scored_ = static_cast<int>(in[1]);
  guarded_ = static_cast<int>(in[2]);
  weight_sum_ = in[3];
  choice_ = static_cast<int>(choice);
  in += kHead;
  current_ = get_model(nominal_, in);
  prediction_ = get_model(nominal_, in);
  for (int j = 0; j < kQuantities; ++j) {
    x_[j] << in[0], in[1];
    P_[j] << in[2], in[3], in[4], in[5];
    in += 6;
  }
  for (int c = 0; c < kFirstCandidates; ++c) {
    j_[c] = *in++;
    candidates_[c] = get_model(nominal_, in);
  }
  ++in;  // N, read above
  const auto n = static_cast<Eigen::Index>(N);
  prev_u_ = Eigen::Map<const Eigen::VectorXd>(in, n);
  prev_y_ = N > 0 ? Eigen::Map<const Eigen::VectorXd>(in + N, n + 1) : Eigen::VectorXd();
  prev_valid_.clear();
  if (N > 0) {
    for (std::size_t k = 0; k <= N; ++k) prev_valid_.push_back(in[2 * N + 1 + k] != 0.0 ? 1 : 0);
    in += 3 * N + 2;
  }
  if (s.size() == before_tail) {
    for (int c = kFirstCandidates; c < kCandidates; ++c) {
      j_[c] = j_[0];
      candidates_[c] = candidates_[0];
    }
    previous_ = current_;
    return;
  }
  for (int c = kFirstCandidates; c < kCandidates; ++c) {
    j_[c] = *in++;
    candidates_[c] = get_model(nominal_, in);
  }
  previous_ = get_model(nominal_, in);
}

}  // namespace akfilc
