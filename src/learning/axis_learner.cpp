#include <chrono>
#include <limits>
#include <stdexcept>

#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/learning_bandwidth.hpp>

namespace akfilc {

namespace {

/// rho from the learning bandwidth on this axis's nominal model, where one is given.
LearnerConfig resolved(LearnerConfig c, const ArxModel& nominal) {
  if (c.weights.bandwidth_hz > 0.0)
    c.weights.rho = bandwidth_rho(nominal, c.weights.q, c.weights.bandwidth_hz, c.period);
  return c;
}

}  // namespace

AxisLearner::AxisLearner(const ArxModel& nominal, double x0, const Eigen::VectorXd& reference,
                         const LearnerConfig& config)
    : nominal_(nominal),
      x0_(x0),
      cfg_(resolved(config, nominal)),
      predictor_(config.predictor, nominal, config.predictor_config),
      law_(cfg_.weights, config.solver),
      guard_(config.divergence),
      u_(Eigen::VectorXd::Zero(reference.size())),
      prior_(nominal),
      planner_(config.within_trial, cfg_.weights, config.period),
      scratch_law_(cfg_.weights, config.solver) {
  guard_.set_idle_error(
      (reference - free_response(nominal, x0, static_cast<int>(reference.size()))).norm());
}

LearnOutcome AxisLearner::learn(const Eigen::VectorXd& e_i,
                                const std::optional<TrialEstimate>& estimate,
                                const TrialSignals* signals) {
  if (!cfg_.adaptive) return apply(e_i, nominal_, Forecast{nominal_, nominal_, 0.0}, "nominal");
  // G^_i is what the filter ended the trial with (the prior itself if it never updated).
  ArxModel current = estimate ? estimate->model : prior_;
  const int guarded = predictor_.guarded();
  if (estimate) {
    const std::optional<CandidateTracking::Scores> tracked =
        tracking_score(*estimate, e_i, signals);
    // Without it (the plant did not get the plan: a within-trial correction, a clamp, the
    // filter), the predictor scores the output; every candidate is scored alike either way.
    predictor_.observe(*estimate, signals, tracked ? &*tracked : nullptr);
  }
  const Eigen::VectorXd u_i = u_;
  const Forecast forecast = predictor_.forecast();
  const ArxModel& next = forecast.model;
  std::string event;
  if (predictor_.guarded() > guarded) event = "next model: " + predictor_.guard_reason();
  // The law's G^_i passes the same guard as the prediction (docs/algorithm.md, "The model guard").
  if (const std::string why = model_problem(current, nominal_, cfg_.predictor_config.guard());
      !why.empty()) {
    current = next;
    ++current_fallbacks_;
    event += (event.empty() ? "" : "; ") + std::string("current model: ") + why;
  }
  LearnOutcome out = apply(e_i, current, forecast, predictor_.describe());
  if (tracks() && !out.diverged) {
    const auto t0 = std::chrono::steady_clock::now();
    tracking_.plan(scratch_law_, current, predictor_, x0_, u_i, e_i, u_);
    out.solve_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (cfg_.predictor == PredictorKind::automatic) out.scores = predictor_.scores();
  out.guarded = predictor_.guarded() + current_fallbacks_;
  out.guard_event = event;
  prior_ = next;
  return out;
}

// auto's candidates are scored by the tracking their plans gave (candidate_tracking.hpp).
bool AxisLearner::tracks() const {
  return cfg_.predictor == PredictorKind::automatic;
}

std::optional<CandidateTracking::Scores> AxisLearner::tracking_score(
    const TrialEstimate& estimate, const Eigen::VectorXd& e_i, const TrialSignals* signals) const {
  // u_ is what the plant received (learn_trial sets it); the estimate must pass the model guard.
  if (!tracks() || signals == nullptr ||
      !model_problem(estimate.model, nominal_, cfg_.predictor_config.guard()).empty())
    return std::nullopt;
  return tracking_.score(estimate.model, u_, e_i, signals->valid);
}

LearnOutcome AxisLearner::learn_with_models(const Eigen::VectorXd& e_i, const ArxModel& current,
                                            const ArxModel& next) {
  return apply(e_i, current, Forecast{next, next, 0.0}, "oracle");
}

LearnOutcome AxisLearner::apply(const Eigen::VectorXd& e_i, const ArxModel& current,
                                const Forecast& forecast, const std::string& predictor) {
  const ArxModel& next = forecast.model;
  LearnOutcome out;
  out.scores.fill(std::numeric_limits<double>::quiet_NaN());
  out.error = error_stats(e_i);
  out.current = current;
  out.next = next;
  out.predictor = predictor;
  out.rho = cfg_.weights.rho;
  out.diverged = guard_.observe(out.error.norm);
  out.monotonic = guard_.monotonic();
  if (out.diverged) {
    // Stop learning: the input stays the last one planned, and the caller must stop the run.
    out.divergence_reason = guard_.reason();
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  u_ = law_.update(current, forecast, x0_, u_, e_i);
  out.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.contraction = contraction_factor(next, cfg_.weights, static_cast<int>(e_i.size()),
                                       cfg_.contraction_iterations);
  return out;
}

}  // namespace akfilc

namespace akfilc {

std::vector<std::pair<std::string, std::vector<double>>> AxisLearner::export_state() const {
  std::vector<double> prior(static_cast<std::size_t>(prior_.parameter_count()));
  prior_.to_theta(prior.data());
  return {{"input", std::vector<double>(u_.data(), u_.data() + u_.size())},
          {"prior", prior},
          {"predictor", predictor_.export_state()},
          {"guard", guard_.export_state()},
          {"within_trial", planner_.export_state()},
          {"candidate_plans", tracking_.export_state()}};
}

void AxisLearner::import_state(
    const std::vector<std::pair<std::string, std::vector<double>>>& state) {
  const auto find = [&](const std::string& key) -> const std::vector<double>& {
    for (const auto& [k, v] : state) {
      if (k == key) return v;
    }
    throw std::invalid_argument("learner state has no '" + key + "'");
  };
  const auto& input = find("input");
  if (static_cast<Eigen::Index>(input.size()) != u_.size()) {
    throw std::invalid_argument("stored input has " + std::to_string(input.size()) +
                                " samples, N is " + std::to_string(u_.size()));
  }
  const auto& prior = find("prior");
  if (static_cast<int>(prior.size()) != nominal_.parameter_count()) {
    throw std::invalid_argument("stored prior model has other orders");
  }
  predictor_.import_state(find("predictor"));
  guard_.import_state(find("guard"));
  tracking_.clear();  // absent in states before it existed: the next score is the output's
  for (const auto& [k, v] : state) {
    if (k == "within_trial") planner_.import_state(v);  // absent in states before it existed
    if (k == "candidate_plans") tracking_.import_state(v, u_.size());
  }
  u_ = Eigen::Map<const Eigen::VectorXd>(input.data(), static_cast<Eigen::Index>(input.size()));
  prior_ = ArxModel::from_theta(nominal_.na, nominal_.nb, prior.data());
}

}  // namespace akfilc
