// The learning section: the weights, solver, predictor and error source, and the settings blocks
// it shares with scenario files (config/settings_blocks.hpp), so that a block can be copied
// between a scenario and a daemon configuration unchanged. Every key counts for the learned
// state.

#include "config_sections.hpp"
#include <akfilc/config/settings_blocks.hpp>

namespace akfilc::daemon::detail {

namespace {

template <class T>
void hash_block(Canonical& s, const std::string& prefix, const T& c) {
  for (const BlockField<T>& f : block_fields(&c)) {
    if (const auto* d = std::get_if<double T::*>(&f.member)) {
      s.number(prefix + f.key, c.*(*d));
    } else if (const auto* i = std::get_if<int T::*>(&f.member)) {
      s.integer(prefix + f.key, c.*(*i));
    } else {
      s.integer(prefix + f.key, c.*std::get<bool T::*>(f.member) ? 1 : 0);
    }
  }
}

}  // namespace

// Without the correction its settings never reach the learning, so such a block hashes as one
// fixed block (the defaults with a 5 Hz filter, as such axes' state files were hashed): a change
// of the defaults keeps their state.
void hash_within_trial(Canonical& s, const std::string& prefix, const WithinTrialConfig& w) {
  s.text(prefix + "mode", to_string(w.mode));
  if (w.mode == WithinTrialMode::off) {
    WithinTrialConfig hashed;
    hashed.filter_cutoff = 5.0;
    hash_block(s, prefix, hashed);
    return;
  }
  hash_block(s, prefix, w);
}

namespace {

struct NoContext {};  // the section's keys are independent of each other
using LearningField = SectionField<LearningConfig, NoContext>;
// In reading order (the order of the hash too).
const LearningField kLearningFields[] = {
    {"q, rho, bandwidth_hz",
     [](YamlMap& m, LearningConfig& l, NoContext&) { read_weights(m, l.weights, 0.0); },
     [](Canonical& s, const LearningConfig& l) {
       s.number("q", l.weights.q);
       s.number("rho", l.weights.rho);
       // Hashed only when set, so that the states learned before the key existed still fit.
       if (l.weights.bandwidth_hz > 0.0) s.number("bandwidth_hz", l.weights.bandwidth_hz);
     }},
    {"solver",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       l.solver = parse_solver(m.choice("solver", to_string(l.solver), {"riccati", "dense"}));
     },
     [](Canonical& s, const LearningConfig& l) { s.text("solver", to_string(l.solver)); }},
    {"predictor",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       l.predictor = parse_predictor(
           m.choice("predictor", to_string(l.predictor), {"hold", "trend", "auto"}));
     },
     [](Canonical& s, const LearningConfig& l) { s.text("predictor", to_string(l.predictor)); }},
    {"error_source",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       l.error_source = m.choice("error_source", "measured", {"measured", "filtered"}) == "filtered"
                            ? ErrorSource::filtered
                            : ErrorSource::measured;
     },
     [](Canonical& s, const LearningConfig& l) {
       s.text("error_source", l.error_source == ErrorSource::filtered ? "filtered" : "measured");
     }},
    {"min_update_fraction",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       l.min_update_fraction =
           m.number("min_update_fraction", l.min_update_fraction, Range::closed(0, 1));
     },
     [](Canonical& s, const LearningConfig& l) {
       s.number("min_update_fraction", l.min_update_fraction);
     }},
    {"filter",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       if (auto f = m.map("filter")) read_filter(*f, l.filter);
     },
     [](Canonical& s, const LearningConfig& l) { hash_block(s, "filter.", l.filter); }},
    {"state_filter",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       if (auto f = m.map("state_filter")) read_state_filter(*f, l.state_filter);
     },
     [](Canonical& s, const LearningConfig& l) { hash_block(s, "state_filter.", l.state_filter); }},
    {"predictor_settings",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       if (auto f = m.map("predictor_settings")) read_predictor_settings(*f, l.predictor_config);
     },
     [](Canonical& s, const LearningConfig& l) {
       hash_block(s, "predictor.", l.predictor_config);
     }},
    {"divergence",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       if (auto f = m.map("divergence")) read_divergence(*f, l.divergence);
     },
     [](Canonical& s, const LearningConfig& l) { hash_block(s, "divergence.", l.divergence); }},
    {"within_trial",
     [](YamlMap& m, LearningConfig& l, NoContext&) {
       if (auto f = m.map("within_trial")) read_within_trial(*f, l.within_trial);
     },
     [](Canonical& s, const LearningConfig& l) {
       hash_within_trial(s, "within_trial.", l.within_trial);
     }},
};

static_assert(sizeof(Weights) == 3 * sizeof(double), "Weights changed: update kLearningFields");

}  // namespace

void read_learning(Reading& r, DaemonConfig& c) {
  r.learning = r.root.map("learning");
  if (r.learning) {
    NoContext none;
    for (const LearningField& f : kLearningFields) f.read(*r.learning, c.learning, none);
    r.learning->finish();
  }
}

void hash_learning(Canonical& s, const LearningConfig& l) {
  for (const LearningField& f : kLearningFields) {
    if (f.hash) f.hash(s, l);
  }
}

}  // namespace akfilc::daemon::detail
