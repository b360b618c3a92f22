#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/learning/axis_learner.hpp>

namespace akfilc {

Method parse_method(const std::string& name) {
  if (name == "pid") return Method::pid;
  if (name == "norm-ilc") return Method::norm_ilc;
  if (name == "akf-hold") return Method::akf_hold;
  if (name == "akf-trend") return Method::akf_trend;
  if (name == "akf-auto") return Method::akf_auto;
  if (name == "oracle") return Method::oracle;
  throw std::invalid_argument("unknown method '" + name +
                              "' (expected pid, norm-ilc, akf-hold, akf-trend, akf-auto, oracle)");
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
    case Method::oracle:
      return "oracle";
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

ArxModel true_model(const AxisPlant& plant, int trial) {
  const AxisTrialParameters p = plant.parameters(trial);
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
};

}  // namespace

MethodRun run_method(const Scenario& s, Method method, const Progress& progress) {
  if (s.reference.axes() != static_cast<int>(s.axes.size()) || s.reference.samples() != s.samples) {
    throw std::invalid_argument("scenario: the reference does not match the axes or N");
  }
  if (method == Method::oracle) {
    for (const auto& a : s.axes) {
      if (a.plant.tf.order() > kMaxNa) throw std::invalid_argument("oracle: plant order too high");
    }
  }
  const int N = s.samples;
  const bool learns = method != Method::pid;
  const bool adaptive =
      method == Method::akf_hold || method == Method::akf_trend || method == Method::akf_auto;

  std::vector<AxisRunner> axes;
  axes.reserve(s.axes.size());
  for (std::size_t j = 0; j < s.axes.size(); ++j) {
    const AxisScenario& a = s.axes[j];
    AxisRunner r{a, AxisPlant(a.plant, s.seed, static_cast<int>(j)), Pid(a.pid, s.period), nullptr,
                 nullptr};
    // Every method gets the filters, so that the filtered output is there to compare; only the
    // adaptive ones plan with the estimate.
    r.estimator = std::make_unique<AxisEstimator>(a.nominal, a.plant.x0, s.filter, s.state_filter);
    if (learns) {
      LearnerConfig lc;
      lc.weights = s.weights;
      lc.solver = s.solver;
      lc.adaptive = adaptive;
      lc.predictor = method == Method::akf_hold    ? PredictorKind::hold
                     : method == Method::akf_trend ? PredictorKind::trend
                                                   : PredictorKind::automatic;
      lc.predictor_config = s.predictor;
      lc.divergence = s.divergence;
      const Eigen::VectorXd ref = s.reference.tracked(static_cast<int>(j));
      r.learner = std::make_unique<AxisLearner>(a.nominal, a.plant.x0, ref, lc);
    }
    axes.push_back(std::move(r));
  }

  MethodRun run;
  run.method = method;
  run.final_trace.resize(axes.size());
  Eigen::VectorXd y(N + 1), yt(N + 1), yf(N + 1), u(N), e(N);
  for (int i = 0; i < s.trials && !run.diverged; ++i) {
    std::vector<AxisTrialRecord> records(axes.size());
    for (std::size_t j = 0; j < axes.size(); ++j) {
      AxisRunner& ax = axes[j];
      const Eigen::VectorXd r = s.reference.table().col(static_cast<Eigen::Index>(j));
      const PlantSample s0 = ax.plant.begin_trial(i);
      y(0) = s0.measured;
      yt(0) = s0.position;
      yf(0) = s0.measured;
      const ArxModel prior = learns && adaptive ? ax.learner->prior() : ax.cfg.nominal;
      ax.estimator->begin_trial(prior, s0.measured);
      ax.pid.reset();
      for (int k = 0; k < N; ++k) {
        u(k) = learns ? ax.learner->input()(k) : ax.pid.update(r(k) - y(k));
        const PlantSample sk = ax.plant.step(u(k));
        y(k + 1) = sk.measured;
        yt(k + 1) = sk.position;
        yf(k + 1) = ax.estimator->step(u(k), sk.measured);
      }
      const auto& used = s.error_source == ErrorSource::filtered ? yf : y;
      e = r.tail(N) - used.tail(N);
      const Eigen::VectorXd e_meas = r.tail(N) - y.tail(N);
      AxisTrialRecord& rec = records[j];
      rec.trial = i;
      rec.axis = static_cast<int>(j);
      const ErrorStats es = error_stats(e_meas);
      rec.mae = es.mae;
      rec.rms = es.rms;
      rec.max_abs = es.max_abs;
      rec.mae_true = (r.tail(N) - yt.tail(N)).cwiseAbs().mean();
      const AxisTrialParameters tp = ax.plant.parameters(i);
      rec.a_true = tp.a[0];
      rec.b_true = tp.b[0];
      rec.o_true = tp.offset;
      rec.contraction = std::numeric_limits<double>::quiet_NaN();
      if (learns) {
        LearnOutcome out;
        if (method == Method::oracle) {
          out = ax.learner->learn_with_models(e, true_model(ax.plant, i),
                                              true_model(ax.plant, i + 1));
        } else {
          std::optional<TrialEstimate> est;
          const auto& st = ax.estimator->parameter_filter().stats();
          if (adaptive && st.updates >= s.min_update_fraction * N) est = ax.estimator->estimate();
          out = ax.learner->learn(e, est);
        }
        rec.contraction = out.contraction;
        rec.monotonic = out.monotonic;
        rec.predictor = out.predictor;
        rec.a_hat = out.next.a[0];
        rec.b_hat = out.next.b[0];
        rec.o_hat = out.next.offset();
        if (out.diverged && !run.diverged) {
          run.diverged = true;
          run.diverged_trial = i;
          run.diverged_reason = ax.cfg.plant.name + ": " + out.divergence_reason;
        }
      } else {
        rec.predictor = "none";
        rec.a_hat = ax.cfg.nominal.a[0];
        rec.b_hat = ax.cfg.nominal.b[0];
        rec.o_hat = ax.cfg.nominal.offset();
      }
      AxisTrace& tr = run.final_trace[j];
      tr.r = r;
      tr.y = y;
      tr.y_true = yt;
      tr.y_filtered = yf;
      tr.u = u;
    }
    run.trials.push_back(std::move(records));
    if (progress) progress(run, i);
  }
  return run;
}

}  // namespace akfilc
