#include <cmath>
#include <stdexcept>
#include <string>

#include <akfilc/learning/candidate_tracking.hpp>

namespace akfilc {

void CandidateTracking::plan(IlcLaw& law, const ArxModel& current, const Predictor& predictor,
                             double x0, const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i,
                             const Eigen::VectorXd& chosen) {
  for (int c = 0; c < kCandidates; ++c) {
    plans_[c] = c == predictor.choice()
                    ? chosen
                    : law.update(current, predictor.candidate_forecast(c), x0, u_i, e_i);
  }
  chosen_ = chosen;
}

std::optional<CandidateTracking::Scores> CandidateTracking::score(const ArxModel& estimate,
                                                                  const Eigen::VectorXd& applied,
                                                                  const Eigen::VectorXd& e,
                                                                  const std::uint8_t* valid) const {
  if (!planned() || applied.size() != chosen_.size() || e.size() != chosen_.size())
    return std::nullopt;
  // The plant must have received the plan itself (to rounding), or the counterfactual is void.
  if (!((applied - chosen_).norm() <= 1e-9 * chosen_.norm())) return std::nullopt;
  Scores out{};
  for (int c = 0; c < kCandidates; ++c) {
    out[c] = valid_mean_square(e - apply_lifted(estimate, plans_[c] - chosen_), valid);
    if (!std::isfinite(out[c])) return std::nullopt;
  }
  return out;
}

void CandidateTracking::clear() {
  chosen_.resize(0);
  for (auto& p : plans_) p.resize(0);
}

std::vector<double> CandidateTracking::export_state() const {
  if (!planned()) return {};
  std::vector<double> out(chosen_.data(), chosen_.data() + chosen_.size());
  for (const auto& p : plans_) out.insert(out.end(), p.data(), p.data() + p.size());
  return out;
}

void CandidateTracking::import_state(const std::vector<double>& state, Eigen::Index samples) {
  if (state.empty()) {
    clear();
    return;
  }
  const auto n = static_cast<std::size_t>(samples);
  if (state.size() != (1 + kCandidates) * n) {
    throw std::invalid_argument("stored candidate plans have " + std::to_string(state.size()) +
                                " numbers, expected " + std::to_string((1 + kCandidates) * n));
  }
  const auto part = [&](std::size_t i) {
    return Eigen::Map<const Eigen::VectorXd>(state.data() + i * n, samples);
  };
  chosen_ = part(0);
  for (int c = 0; c < kCandidates; ++c) plans_[c] = part(static_cast<std::size_t>(c) + 1);
}

}  // namespace akfilc
