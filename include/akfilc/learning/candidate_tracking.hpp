#pragma once
// auto's score by the tracking each candidate gives (docs/algorithm.md 5c, spec 10). After trial
// i the law plans u_c for every candidate c, each from its own forecast and the same u_i, e_i;
// trial i+1 runs the chosen one, u*. On the estimate G^_{i+1} of that trial, c's plan would have
// left
//
//     e_c = e_{i+1} - (G^_{i+1} u_c - G^_{i+1} u*)      (the chosen candidate's: e_{i+1} itself)
//
// and its mean square over the valid samples is c's score. Only where the plant received u*: a
// within-trial correction, a clamp or the robustness filter changes what an input does, so the
// counterfactual would not hold, and the predictor scores the output instead (predictor.hpp).

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/predictor.hpp>
#include <akfilc/learning/ilc_law.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

class CandidateTracking {
 public:
  static constexpr int kCandidates = Predictor::kCandidates;
  using Scores = std::array<double, kCandidates>;

  /// After the law planned `chosen` from u_i and e_i with `current`: every other candidate's
  /// plan (the chosen one's is `chosen`). `law` is a scratch law with the same weights.
  void plan(IlcLaw& law, const ArxModel& current, const Predictor& predictor, double x0,
            const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i, const Eigen::VectorXd& chosen);
  /// After the next trial (e = r - y, k = 1..N; valid indexes y(0..N), nullptr: all valid): the
  /// scores on that trial's estimate, or nullopt without plans, where `applied` is not the chosen
  /// plan, or where a score is not finite.
  std::optional<Scores> score(const ArxModel& estimate, const Eigen::VectorXd& applied,
                              const Eigen::VectorXd& e, const std::uint8_t* valid) const;
  void clear();
  bool planned() const { return chosen_.size() > 0; }

  /// [chosen (N), plan of each candidate (N each)], or empty; import_state throws
  /// std::invalid_argument for any other size than 0 or (1 + kCandidates) N.
  std::vector<double> export_state() const;
  void import_state(const std::vector<double>& state, Eigen::Index samples);

 private:
  Eigen::VectorXd chosen_;
  std::array<Eigen::VectorXd, kCandidates> plans_;
};

}  // namespace akfilc
