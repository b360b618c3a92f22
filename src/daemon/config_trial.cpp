// The trial section (N, period, reference, how many trials and what follows them) and the
// reference, checked against the axes read before it.

#include <cmath>
#include <filesystem>

#include "config_sections.hpp"

namespace akfilc::daemon::detail {

namespace {

using TrialField = SectionField<TrialConfig, Reading>;

// In reading order. The samples, not the file name, count for the learned state: moving the
// CSV keeps the state, editing it does not. The trial count, the limits and what happens after
// the trials can change between runs.
const TrialField kTrialFields[] = {
    {"samples",
     [](YamlMap& m, TrialConfig& t, Reading& r) {
       r.samples_given = m.has("samples");
       t.samples = static_cast<int>(m.integer("samples", t.samples, 1, 10000000));
     },
     [](Canonical& s, const TrialConfig& t) { s.integer("samples", t.samples); }},
    {"period",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.period = m.number("period", t.period, Range::closed(1e-4, 1));
     },
     [](Canonical& s, const TrialConfig& t) { s.number("period", t.period); }},
    {"reference",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.reference_name = m.string("reference", t.reference_name);
       if (t.reference_name.empty())
         m.fail("reference", "expected paper or a CSV file, got an empty string");
     },
     [](Canonical& s, const TrialConfig& t) {
       const Eigen::MatrixXd& r = t.reference.table();
       s.integer("reference_rows", r.rows());
       s.integer("reference_cols", r.cols());
       for (Eigen::Index k = 0; k < r.rows(); ++k) {
         for (Eigen::Index j = 0; j < r.cols(); ++j) s.number("r", r(k, j));
       }
     }},
    {"trials",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.trials = static_cast<int>(m.integer("trials", t.trials, 0, 100000000));
     },
     nullptr},
    {"max_bad_fraction",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.max_bad_fraction =
           m.number("max_bad_fraction", t.max_bad_fraction, Range::half_open(0, 1));
     },
     nullptr},
    {"learning_timeout",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.learning_timeout =
           m.number("learning_timeout", t.learning_timeout, Range{0, 3600, true, false});
     },
     nullptr},
    {"when_done",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.when_done = m.choice("when_done", "exit", {"exit", "idle"}) == "idle"
                         ? TrialConfig::WhenDone::idle
                         : TrialConfig::WhenDone::exit;
     },
     nullptr},
    {"autostart",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.autostart = m.boolean("autostart", t.autostart);
     },
     nullptr},
    {"on_fault",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.on_fault = m.choice("on_fault", "exit", {"exit", "wait"}) == "wait"
                        ? TrialConfig::OnFault::wait
                        : TrialConfig::OnFault::exit;
     },
     nullptr},
    // Not hashed: how a failed write is handled does not change what is learned.
    {"on_persist_failure",
     [](YamlMap& m, TrialConfig& t, Reading&) {
       t.on_persist_failure =
           m.choice("on_persist_failure", "continue", {"continue", "pause"}) == "pause"
               ? TrialConfig::OnPersistFailure::pause
               : TrialConfig::OnPersistFailure::cont;
     },
     nullptr},
};

void read_reference(Reading& r, DaemonConfig& c) {
  TrialConfig& t = c.trial;
  const int n_axes = static_cast<int>(c.axes.size());
  if (t.reference_name == "paper") {
    if (n_axes != 2) {
      const std::string what = "the paper reference has two axes but the file has " +
                               std::to_string(n_axes) + "; give a CSV reference";
      if (r.trial) r.trial->fail("reference", what);
      r.root.fail("axes", what);
    }
    t.reference = paper_reference(t.samples);
    return;
  }
  std::filesystem::path csv(t.reference_name);
  if (csv.is_relative()) csv = std::filesystem::path(r.root.directory()) / csv;
  try {
    t.reference = load_reference_csv(csv.string(), n_axes);
  } catch (const ReferenceError& e) {
    // Name the configuration key as well as the CSV's own file and line.
    try {
      r.trial->fail("reference", e.what());
    } catch (const ConfigError& with_key) {
      throw ReferenceError(with_key.what());
    }
  }
  if (r.samples_given && t.reference.samples() != t.samples) {
    r.trial->fail("samples", "is " + std::to_string(t.samples) + " but the reference " +
                                 csv.string() +
                                 " has N = " + std::to_string(t.reference.samples()) +
                                 " (rows k = 0..N); leave samples unset or make them equal");
  }
  t.samples = t.reference.samples();
}

// The reference against each axis's limits: a reference the axis cannot follow would trip the
// safety checks on every trial, so it is a configuration error, not a run-time fault.
void check_reference(Reading& r, const DaemonConfig& c) {
  for (std::size_t j = 0; j < c.axes.size(); ++j) {
    const AxisConfig& ax = c.axes[j];
    const auto ref = c.trial.reference.table().col(static_cast<Eigen::Index>(j));
    auto fail_axis = [&](const std::string& key, const std::string& what) {
      if (!r.axis_maps.empty()) r.axis_maps[j].fail(key, what);
      if (r.trial) r.trial->fail("reference", "axis " + ax.name + ": " + what);
      r.root.fail("trial", "axis " + ax.name + ": " + what);
    };
    if (std::abs(ref(0) - ax.x0) > ax.max_step) {
      fail_axis("x0", "the axis homes to " + format(ax.x0) +
                          " but the reference starts at r(0) = " + format(ref(0)) +
                          ", a jump beyond max_step " + format(ax.max_step));
    }
    for (Eigen::Index k = 0; k + 1 < ref.size(); ++k) {
      if (!(std::abs(ref(k + 1) - ref(k)) < ax.max_step)) {
        fail_axis("max_step", format(ax.max_step) + " is below the reference's own step " +
                                  format(std::abs(ref(k + 1) - ref(k))) +
                                  " at k = " + std::to_string(k + 1) +
                                  "; every trial would be rejected as impossible");
      }
    }
    const double peak = ref.cwiseAbs().maxCoeff() + ax.following_error_max;
    if (peak / ax.position_step > kInt32Max) {
      fail_axis("position_step", format(ax.position_step) +
                                     " m per count cannot represent the reference plus the "
                                     "following-error limit (" +
                                     format(peak) + " m) in the drive's INTEGER32 position");
    }
  }
}

}  // namespace

void read_trial(Reading& r, DaemonConfig& c) {
  r.trial = r.root.map("trial");
  if (r.trial) {
    for (const TrialField& f : kTrialFields) f.read(*r.trial, c.trial, r);
    r.trial->finish();
  }
  read_reference(r, c);
  check_reference(r, c);
}

void hash_trial(Canonical& s, const TrialConfig& t) {
  for (const TrialField& f : kTrialFields) {
    if (f.hash) f.hash(s, t);
  }
}

}  // namespace akfilc::daemon::detail
