#include "trial_learner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::daemon {

namespace {

// How often a state that could not be written is tried again while the learner waits.
constexpr auto kRetryPeriod = std::chrono::seconds(1);

/// What the correction's guard did after a trial, for the log and the report (empty: nothing).
std::string correction_event(const CorrectionCounters& before, const CorrectionCounters& now,
                             const CorrectionReport& trial, double structure_limit) {
  if (std::isnan(before.structure_excess) && now.structure_excess > structure_limit) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "the data do not fit the model's structure (residual correlation %.2f above "
                  "the noise's at lag %d): correction off",
                  now.structure_excess, now.structure_lag);
    return text;
  }
  if (now.backoffs <= before.backoffs) return {};
  if (trial.cut)
    return "cut in the trial at sample " + std::to_string(trial.cut_sample) + ": correction off";
  return std::string("the error grew, gain halved") + (now.disabled ? ": correction off" : "");
}

LearnerConfig learner_config(const DaemonConfig& c, const AxisConfig& a) {
  LearnerConfig l;
  l.within_trial = a.within_trial;
  l.period = c.trial.period;
  l.weights = c.learning.weights;
  l.solver = c.learning.solver;
  l.adaptive = true;
  l.predictor = c.learning.predictor;
  l.predictor_config = c.learning.predictor_config;
  l.divergence = c.learning.divergence;
  return l;
}

}  // namespace

TrialLearner::TrialLearner(const DaemonConfig& config,
                           const std::vector<Eigen::VectorXd>& reference, TrialHandoff& handoff,
                           SharedState& shared, std::uint64_t config_hash)
    : cfg_(config),
      reference_(reference),
      handoff_(handoff),
      shared_(shared),
      hash_(config_hash),
      N_(config.trial.samples),
      step_config_{config.learning.error_source, config.learning.min_update_fraction} {
  for (std::size_t j = 0; j < cfg_.axes.size(); ++j) {
    const AxisConfig& a = cfg_.axes[j];
    learner_config_.push_back(learner_config(config, a));
    learners_.emplace_back(a.nominal, a.x0, reference_[j].tail(N_), learner_config_[j]);
  }
  good_ = fresh_filters();
  persisted_ = state_for(0, nullptr);
}

std::vector<FilterSnapshot> TrialLearner::fresh_filters() const {
  std::vector<FilterSnapshot> out(cfg_.axes.size());
  for (std::size_t j = 0; j < cfg_.axes.size(); ++j) {
    const AxisConfig& a = cfg_.axes[j];
    AxisEstimator(a.nominal, a.x0, cfg_.learning.filter, cfg_.learning.state_filter).save(out[j]);
  }
  return out;
}

void TrialLearner::restore(const persistence::LearningState& state) {
  for (std::size_t j = 0; j < cfg_.axes.size(); ++j) {
    const persistence::AxisState* st = nullptr;
    for (const auto& s : state.axes) {
      if (s.name == cfg_.axes[j].name) st = &s;
    }
    if (st == nullptr) throw std::invalid_argument("state has no axis '" + cfg_.axes[j].name + "'");
    learners_[j].import_state(st->arrays);
    good_[j].set_persisted(st->get("filter"), st->get("state_filter"));
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  persisted_ = state;
  status_.on_disk_next_trial = state.next_trial;
  status_.learned_next_trial = state.next_trial;
}

void TrialLearner::plan(TrialSlot& slot) noexcept {
  for (std::size_t j = 0; j < learners_.size(); ++j) {
    slot.axes[j].input = learners_[j].input();
    slot.axes[j].prior = learners_[j].prior();
    slot.axes[j].plan = learners_[j].planner().plan();
  }
}

void TrialLearner::plan_first_trial(std::int64_t trial) noexcept {
  TrialSlot& first = handoff_.slot_of(trial);
  plan(first);
  handoff_.learner_give(first, trial);
}

void TrialLearner::run(std::int64_t first_trial) {
  std::int64_t trial = first_trial;
  while (true) {
    TrialSlot* done = handoff_.learner_take(trial, std::chrono::milliseconds(100));
    if (done == nullptr) {
      if (shared_.loop_done.load(std::memory_order_acquire)) break;
      retry_write(false);
      continue;
    }
    if (done->reset) {
      reset(*done, trial);
      continue;
    }
    if (!learn(*done, trial)) break;
    ++trial;
  }
  retry_write(true);  // the last chance to keep what this run learned
}

bool TrialLearner::learn(TrialSlot& done, std::int64_t trial) {
  TrialSlot& next = handoff_.slot_of(trial + 1);
  TrialReport rep;
  rep.trial = trial;
  rep.learned = done.learnable;
  rep.overruns = done.overruns;
  rep.end_realtime_ns = done.end_realtime_ns;
  bool diverged = false;
  for (std::size_t j = 0; j < learners_.size(); ++j)
    learn_axis(j, done, next.axes[j], rep, diverged);
  publish(done, trial);
  if (diverged) {
    shared_.learner_fault.store(true, std::memory_order_release);
    const std::lock_guard<std::mutex> lock(mutex_);
    reports_.push_back(std::move(rep));
    return false;  // nothing more is planned or persisted from a diverging run
  }
  handoff_.learner_give(next, trial + 1);  // the loop may start trial + 1 now
  shared_.next_trial.store(trial + 1, std::memory_order_release);
  persistence::LearningState st = state_for(trial + 1, done.learnable ? nullptr : &next);
  const std::string error = persist(st, pending_aside_);
  rep.state_saved = error.empty();
  rep.persist_error = error;
  const std::lock_guard<std::mutex> lock(mutex_);
  persisted_ = std::move(st);
  note_write(error, trial + 1, true);
  reports_.push_back(std::move(rep));
  return true;
}

void TrialLearner::learn_axis(std::size_t j, const TrialSlot& done, AxisSlot& next,
                              TrialReport& rep, bool& diverged) {
  const AxisSlot& a = done.axes[j];
  const TrialRecord record{reference_[j], a.y,          a.yf,           a.valid.data(),
                           a.applied,     a.filter_end, done.learnable, &a.correction};
  const CorrectionCounters before = learners_[j].planner().counters();
  const TrialLearning step = learn_trial(learners_[j], record, step_config_);
  rep.mae.push_back(step.error.mae);
  AxisReport ar;
  ar.rms = step.error.rms;
  ar.max_error = step.error.max_abs;
  ar.bad_samples = a.bad;
  ar.saturations = a.saturated;
  rep.bad_samples += a.bad;
  rep.saturations += a.saturated;
  if (step.learned) {
    const LearnOutcome& out = step.outcome;
    ar.solve_ms = out.solve_seconds * 1e3;
    rep.solve_ms += ar.solve_ms;
    ar.contraction = out.contraction;
    ar.rho = out.rho;
    for (int p = 0; p < a.filter_end.parameter_count(); ++p) {
      ar.theta.push_back(a.filter_end.raw[static_cast<std::size_t>(p)]);
      ar.theta_std.push_back(a.filter_end.theta_std(p));
    }
    rep.predictor.push_back(out.predictor);
    ar.predictor_scores.assign(out.scores.begin(), out.scores.end());
    ar.model_fallbacks = out.guarded;
    ar.model_guard = out.guard_event;
    diverged = diverged || out.diverged;
    good_[j] = a.filter_end;
    next.input = learners_[j].input();
    next.prior = learners_[j].prior();
    next.plan = step.plan;
  } else {
    rep.predictor.emplace_back("not learned");
    next.input = a.input;
    next.prior = a.prior;
    next.plan = a.plan;
  }
  const CorrectionCounters& wt = learners_[j].planner().counters();
  ar.wt_gain = a.plan.gain;
  ar.wt_active = a.correction.active;
  ar.wt_cut = a.correction.cut;
  ar.wt_backoffs = wt.backoffs;
  ar.wt_filtered = wt.filtered;
  ar.wt_disabled = wt.disabled;
  ar.wt_event =
      correction_event(before, wt, a.correction, learner_config_[j].within_trial.structure_limit);
  rep.axes.push_back(std::move(ar));
}

void TrialLearner::publish(const TrialSlot& done, std::int64_t trial) {
  const std::lock_guard<std::mutex> lock(mutex_);
  traces_.clear();
  for (std::size_t j = 0; j < done.axes.size(); ++j) {
    const AxisSlot& a = done.axes[j];
    traces_.push_back({trial, reference_[j], a.y, a.yf, a.applied});
  }
}

void TrialLearner::reset(TrialSlot& handed, std::int64_t& trial) {
  // The loop waits at home (resetting) and touches no slot until reset_done: both are ours.
  for (std::size_t j = 0; j < learners_.size(); ++j) {
    const AxisConfig& a = cfg_.axes[j];
    learners_[j] = AxisLearner(a.nominal, a.x0, reference_[j].tail(N_), learner_config_[j]);
  }
  good_ = fresh_filters();
  persistence::LearningState st = state_for(0, nullptr);
  pending_aside_ = true;  // the old state kept aside, as --reset-learning
  const std::string error = persist(st, pending_aside_);
  handed.reset = false;
  TrialSlot& first = handoff_.slot_of(0);
  plan(first);
  trial = 0;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    persisted_ = std::move(st);
    traces_.clear();
    note_write(error, 0, true);
  }
  shared_.next_trial.store(0, std::memory_order_release);
  handoff_.learner_give(first, 0);
  shared_.reset_done.store(true, std::memory_order_release);
}

persistence::LearningState TrialLearner::state_for(std::int64_t next_trial,
                                                   const TrialSlot* kept) const {
  persistence::LearningState st;
  st.config_hash = hash_;
  st.next_trial = next_trial;
  for (std::size_t j = 0; j < learners_.size(); ++j) {
    persistence::AxisState a;
    a.name = cfg_.axes[j].name;
    for (auto& [key, values] : learners_[j].export_state()) a.put(key, std::move(values));
    if (kept != nullptr) {
      const Eigen::VectorXd& u = kept->axes[j].input;
      a.put("input", std::vector<double>(u.data(), u.data() + u.size()));
    }
    a.put("filter", good_[j].parameter_state());
    a.put("state_filter", good_[j].state_filter_state());
    st.axes.push_back(std::move(a));
  }
  return st;
}

std::string TrialLearner::persist(const persistence::LearningState& state, bool old_aside) const {
  try {
    const std::string path = persistence::state_path(cfg_.state_dir);
    std::error_code ec;
    if (old_aside && std::filesystem::exists(path, ec)) {
      std::filesystem::rename(
          path, path + ".reset-" + std::to_string(runtime::realtime_ns() / 1000000000), ec);
      if (ec) return "cannot move " + path + " aside: " + ec.message();
    }
    persistence::save_state(cfg_.state_dir, state);
  } catch (const std::exception& ex) {
    return ex.what();
  }
  return {};
}

void TrialLearner::note_write(const std::string& error, std::int64_t next_trial, bool counted) {
  last_write_ = std::chrono::steady_clock::now();
  status_.learned_next_trial = next_trial;
  if (error.empty()) {
    status_.on_disk_next_trial = next_trial;
    status_.unsaved = false;
    status_.last_error.clear();
    pending_aside_ = false;
  } else {
    status_.unsaved = true;
    status_.last_error = error;
    if (counted) {
      ++status_.failures;
      persist_errors_.push_back(error);
    }
  }
  // trial.on_persist_failure: pause. The loop holds at home (Paused) while this is set.
  status_.holding =
      status_.unsaved && cfg_.trial.on_persist_failure == TrialConfig::OnPersistFailure::pause;
  shared_.persist_hold.store(status_.holding, std::memory_order_release);
}

void TrialLearner::retry_write(bool now) {
  // status_ and persisted_ are written by this thread alone: read here without the mutex.
  if (!status_.unsaved) return;
  if (!now && std::chrono::steady_clock::now() - last_write_ < kRetryPeriod) return;
  const std::string error = persist(persisted_, pending_aside_);
  const std::lock_guard<std::mutex> lock(mutex_);
  note_write(error, persisted_.next_trial, false);
}

PersistStatus TrialLearner::persist_status() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

bool TrialLearner::pop_report(TrialReport& r) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (reports_.empty()) return false;
  r = std::move(reports_.front());
  reports_.erase(reports_.begin());
  return true;
}

bool TrialLearner::pop_persist_error(std::string& e) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (persist_errors_.empty()) return false;
  e = std::move(persist_errors_.front());
  persist_errors_.erase(persist_errors_.begin());
  return true;
}

std::vector<TrialTrace> TrialLearner::last_traces() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return traces_;
}

persistence::LearningState TrialLearner::learned_state() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return persisted_;
}

}  // namespace akfilc::daemon
