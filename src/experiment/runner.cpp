#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/trial_learning.hpp>

namespace akfilc {

Method parse_method(const std::string& name) {
  if (name == "pid") return Method::pid;
  if (name == "norm-ilc") return Method::norm_ilc;
  if (name == "akf-hold") return Method::akf_hold;
  if (name == "akf-trend") return Method::akf_trend;
  if (name == "akf-auto") return Method::akf_auto;
  if (name == "akf-auto-wt") return Method::akf_auto_wt;
  if (name == "oracle") return Method::oracle;
  if (name == "oracle-causal") return Method::oracle_causal;
  throw std::invalid_argument("unknown method '" + name +
                              "' (expected pid, norm-ilc, akf-hold, akf-trend, akf-auto, "
                              "akf-auto-wt, oracle, oracle-causal)");
}

std::string to_string(Method m) {
  switch (m) {
    case Method::pid:
      return "pid";
    case Method::norm_ilc:
      return "norm-ilc";
    case Method::akf_hold:
      return "akf-hold";
    case Method::akf_trend:
      return "akf-trend";
    case Method::akf_auto:
      return "akf-auto";
    case Method::akf_auto_wt:
      return "akf-auto-wt";
    case Method::oracle:
      return "oracle";
    case Method::oracle_causal:
      return "oracle-causal";
  }
  return "?";
}

std::vector<Method> default_methods() {
  return {Method::pid, Method::norm_ilc, Method::akf_hold, Method::akf_trend, Method::akf_auto};
}

double MethodRun::steady_mae(int axis, int from) const {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = static_cast<std::size_t>(std::max(from, 0)); i < trials.size(); ++i) {
    sum += trials[i][static_cast<std::size_t>(axis)].mae;
    ++n;
  }
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

namespace {

ArxModel true_model(const AxisPlant& plant, int trial, int random_steps) {
  const AxisTrialParameters p = plant.parameters(trial, random_steps);
  ArxModel m;
  m.na = m.nb = static_cast<int>(p.a.size());
  for (int j = 0; j < m.na; ++j) {
    m.a[j] = p.a[j];
    m.b[j] = p.b[j];
  }
  m.set_offset(p.offset);
  return m;
}

struct AxisRunner {
  const AxisScenario& cfg;
  AxisPlant plant;
  Pid pid;
  std::unique_ptr<AxisEstimator> estimator;
  std::unique_ptr<AxisLearner> learner;
  WithinTrialCorrection correction;  // the loop side of spec section 9, as in the daemon
  double trial_gain = 0.0;           // the correction's gain in the trial just run
};

/// The buffers of one axis's trial, k = 0..N (u: k = 0..N-1).
struct TrialBuffers {
  Eigen::VectorXd y, yt, yf, u;
  FilterSnapshot filter_end;
  explicit TrialBuffers(int N) : y(N + 1), yt(N + 1), yf(N + 1), u(N) {}
};

bool is_adaptive(Method m) {
  return m == Method::akf_hold || m == Method::akf_trend || m == Method::akf_auto ||
         m == Method::akf_auto_wt;
}

/// The axis's within-trial setting for a method: akf-auto-wt forces `inverse`, the baselines and
/// the oracle run without it, the other AKF methods as the scenario says.
WithinTrialConfig within_trial_for(const AxisScenario& a, Method m) {
  WithinTrialConfig c = a.within_trial;
  if (m == Method::akf_auto_wt) c.mode = WithinTrialMode::inverse;
  if (!is_adaptive(m)) c.mode = WithinTrialMode::off;
  return c;
}

AxisRunner make_axis(const Scenario& s, Method method, std::size_t j) {
  const AxisScenario& a = s.axes[j];
  AxisRunner r{a,
               AxisPlant(a.plant, s.seed, static_cast<int>(j)),
               Pid(a.pid, s.period),
               nullptr,
               nullptr,
               {},
               0.0};
  // Every method gets the filters, so that the filtered output is there to compare; only the
  // adaptive ones plan with the estimate.
  r.estimator = std::make_unique<AxisEstimator>(a.nominal, a.plant.x0, s.filter, s.state_filter);
  if (method != Method::pid) {
    LearnerConfig lc;
    lc.weights = s.weights;
    lc.solver = s.solver;
    lc.adaptive = is_adaptive(method);
    lc.predictor = method == Method::akf_hold    ? PredictorKind::hold
                   : method == Method::akf_trend ? PredictorKind::trend
                                                 : PredictorKind::automatic;
    lc.predictor_config = s.predictor;
    lc.divergence = s.divergence;
    lc.within_trial = within_trial_for(a, method);
    lc.period = s.period;
    const Eigen::VectorXd ref = s.reference.tracked(static_cast<int>(j));
    r.learner = std::make_unique<AxisLearner>(a.nominal, a.plant.x0, ref, lc);
  }
  return r;
}

/// Trial i on the plant: the learner's input (or the PID's), the filters alongside.
void run_trial(AxisRunner& ax, Method method, const Eigen::VectorXd& r, int i, TrialBuffers& b) {
  const bool learns = ax.learner != nullptr;
  const PlantSample s0 = ax.plant.begin_trial(i);
  b.y(0) = s0.measured;
  b.yt(0) = s0.position;
  b.yf(0) = s0.measured;
  const ArxModel prior = learns && is_adaptive(method) ? ax.learner->prior() : ax.cfg.nominal;
  ax.estimator->begin_trial(prior, s0.measured);
  ax.pid.reset();
  const CorrectionPlan plan = learns ? ax.learner->planner().plan() : CorrectionPlan{};
  ax.trial_gain = plan.gain;
  ax.correction.begin_trial(plan, learns ? ax.learner->input().cwiseAbs().maxCoeff() : 0.0);
  for (Eigen::Index k = 0; k < b.u.size(); ++k) {
    if (learns) {
      b.u(k) = ax.correction.input(static_cast<int>(k), ax.learner->input()(k), r(k + 1),
                                   r(k) - b.y(k), true, ax.estimator->parameter_filter());
    } else {
      b.u(k) = ax.pid.update(r(k) - b.y(k));
    }
    const PlantSample sk = ax.plant.step(b.u(k));
    b.y(k + 1) = sk.measured;
    b.yt(k + 1) = sk.position;
    b.yf(k + 1) = ax.estimator->step(b.u(k), sk.measured);
  }
  ax.estimator->save(b.filter_end);
}

/// The record's learning columns from the step (or the nominal model without learning).
void learn(const Scenario& s, Method method, AxisRunner& ax, const Eigen::VectorXd& r, int i,
           const TrialBuffers& b, AxisTrialRecord& rec, MethodRun& run) {
  const TrialRecord record{r, b.y, b.yf, nullptr, b.u, b.filter_end, true, &ax.correction.report()};
  std::optional<GivenModels> given;
  if (method == Method::oracle || method == Method::oracle_causal) {
    const int steps = method == Method::oracle ? i + 1 : i;  // causal: no step yet to come
    given = GivenModels{true_model(ax.plant, i, i), true_model(ax.plant, i + 1, steps)};
  }
  const TrialLearning step =
      learn_trial(*ax.learner, record, {s.error_source, s.min_update_fraction}, given);
  const LearnOutcome& out = step.outcome;
  rec.contraction = out.contraction;
  rec.rho = out.diverged ? std::numeric_limits<double>::quiet_NaN() : out.rho;
  rec.monotonic = out.monotonic;
  rec.predictor = out.predictor;
  rec.scores = out.scores;
  rec.guarded = out.guarded;
  rec.a_hat = out.next.a[0];
  rec.b_hat = out.next.b[0];
  rec.o_hat = out.next.offset();
  rec.next = out.next;
  const CorrectionCounters& wt = ax.learner->planner().counters();
  rec.wt_gain = ax.trial_gain;
  rec.wt_active = ax.correction.report().active;
  rec.wt_backoffs = wt.backoffs;
  rec.wt_cuts = wt.cuts;
  rec.wt_filtered = wt.filtered;
  rec.wt_structure = wt.structure_excess;
  if (out.diverged && !run.diverged) {
    run.diverged = true;
    run.diverged_trial = i;
    run.diverged_reason = ax.cfg.plant.name + ": " + out.divergence_reason;
  }
}

AxisTrialRecord record_trial(const Scenario& s, Method method, AxisRunner& ax, std::size_t j, int i,
                             const TrialBuffers& b, MethodRun& run) {
  const Eigen::VectorXd r = s.reference.table().col(static_cast<Eigen::Index>(j));
  const auto N = static_cast<Eigen::Index>(b.u.size());
  AxisTrialRecord rec;
  rec.trial = i;
  rec.axis = static_cast<int>(j);
  const ErrorStats es = trial_error(r, b.y, nullptr);
  rec.mae = es.mae;
  rec.rms = es.rms;
  rec.max_abs = es.max_abs;
  rec.mae_true = (r.tail(N) - b.yt.tail(N)).cwiseAbs().mean();
  const AxisTrialParameters tp = ax.plant.parameters(i);
  rec.a_true = tp.a[0];
  rec.b_true = tp.b[0];
  rec.o_true = tp.offset;
  rec.plant = tp;
  rec.contraction = std::numeric_limits<double>::quiet_NaN();
  rec.rho = rec.contraction;
  if (ax.learner) {
    learn(s, method, ax, r, i, b, rec, run);
  } else {
    rec.predictor = "none";
    rec.scores.fill(std::numeric_limits<double>::quiet_NaN());
    rec.a_hat = ax.cfg.nominal.a[0];
    rec.b_hat = ax.cfg.nominal.b[0];
    rec.o_hat = ax.cfg.nominal.offset();
    rec.next = ax.cfg.nominal;
  }
  run.final_trace[j] = {r, b.y, b.yt, b.yf, b.u};
  return rec;
}

void check_scenario(const Scenario& s, Method method) {
  if (s.reference.axes() != static_cast<int>(s.axes.size()) || s.reference.samples() != s.samples) {
    throw std::invalid_argument("scenario: the reference does not match the axes or N");
  }
  if (method == Method::oracle || method == Method::oracle_causal) {
    for (const auto& a : s.axes) {
      if (a.plant.tf.order() > kMaxNa) throw std::invalid_argument("oracle: plant order too high");
    }
  }
}

}  // namespace

MethodRun run_method(const Scenario& s, Method method, const Progress& progress) {
  check_scenario(s, method);
  std::vector<AxisRunner> axes;
  axes.reserve(s.axes.size());
  for (std::size_t j = 0; j < s.axes.size(); ++j) axes.push_back(make_axis(s, method, j));

  MethodRun run;
  run.method = method;
  run.final_trace.resize(axes.size());
  TrialBuffers b(s.samples);
  for (int i = 0; i < s.trials && !run.diverged; ++i) {
    std::vector<AxisTrialRecord> records(axes.size());
    for (std::size_t j = 0; j < axes.size(); ++j) {
      const Eigen::VectorXd r = s.reference.table().col(static_cast<Eigen::Index>(j));
      run_trial(axes[j], method, r, i, b);
      records[j] = record_trial(s, method, axes[j], j, i, b, run);
    }
    run.trials.push_back(std::move(records));
    if (progress) progress(run, i);
  }
  return run;
}

}  // namespace akfilc
