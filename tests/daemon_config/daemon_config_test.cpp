// The daemon's configuration: the shipped files load and agree with the files they must match
// (drive-sim.yaml, the paper scenario), a corpus of broken files each names the offending key
// and line, and the learning hash covers exactly what the learned state depends on.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;
using namespace akfilc::daemon;
namespace fs = std::filesystem;

namespace {

std::string source(const std::string& rel) {
  return std::string(AKFILC_SOURCE_DIR) + "/" + rel;
}

// A fresh directory per test, so that relative paths (reference CSV, scenario) resolve against
// the configuration file's own folder as they do in production.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = ::testing::TempDir() + "akfilc-daemon-config-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) {
      throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
    }
    dir_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
};

DaemonConfig load_text(const std::string& yaml) {
  TempDir dir;
  return load_daemon_config(dir.write("daemon.yaml", yaml));
}

std::uint64_t hash_of(const std::string& yaml) {
  return learning_hash(load_text(yaml));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::invalid_argument("no '" + from + "' in the text");
  return text.replace(at, from.size(), to);
}

// The paper's profile as CSV at full precision: the same samples as `reference: paper`, with
// `bump` added to r(row, 0).
std::string paper_csv(int samples, int row = -1, double bump = 0.0) {
  Eigen::MatrixXd r = paper_reference(samples).table();
  if (row >= 0) r(row, 0) += bump;
  std::string out = "x,y\n";
  char buf[64];
  for (int k = 0; k <= samples; ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", r(k, 0), r(k, 1));
    out += buf;
  }
  return out;
}

// Socketcan axes need an explicit model; these are the paper's.
const char* kSocketcanAxes = R"(axes:
  - name: X
    node: 1
    model: {numerator: [0.000691], denominator: [1, -0.9324]}
  - name: Y
    node: 2
    x0: 0.02
    model: {numerator: [0.000980], denominator: [1, -0.9608]}
)";

}  // namespace

// --- the shipped files -----------------------------------------------------------------------

TEST(ShippedConfig, DefaultLoadsThePapersAxesOnTheSimulatedDrives) {
  const DaemonConfig c = load_daemon_config(source("config/default.yaml"));
  EXPECT_EQ(c.bus.backend, BusBackend::simulated);
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_EQ(c.axes[0].name, "X");
  EXPECT_EQ(c.axes[0].node, 1U);
  EXPECT_EQ(c.axes[1].name, "Y");
  EXPECT_EQ(c.axes[1].node, 2U);
  EXPECT_EQ(c.axes[1].x0, 0.02);
  EXPECT_EQ(c.trial.samples, 200);
  EXPECT_EQ(c.trial.reference.samples(), 200);
  EXPECT_EQ(c.trial.reference.axes(), 2);
  EXPECT_EQ(c.state_dir, "out/state");
  ASSERT_EQ(c.bus.simulation.axes.size(), 2U);
  EXPECT_EQ(c.bus.simulation.axes[1].plant_index, 1);
  EXPECT_EQ(c.bus.simulation.seed, 1U);
}

TEST(ShippedConfig, DefaultSpellsOutTheBuiltInDefaults) {
  // default.yaml lists every key with its default value; so it must hash like an empty file.
  const DaemonConfig shipped = load_daemon_config(source("config/default.yaml"));
  const DaemonConfig minimal = load_text("machine_id: m\n");
  EXPECT_EQ(learning_hash(shipped), learning_hash(minimal));
  EXPECT_EQ(shipped.trial.trials, minimal.trial.trials);
  EXPECT_EQ(shipped.trial.max_bad_fraction, minimal.trial.max_bad_fraction);
  EXPECT_EQ(shipped.trial.learning_timeout, minimal.trial.learning_timeout);
  EXPECT_EQ(shipped.trial.on_fault, minimal.trial.on_fault);
  EXPECT_EQ(minimal.trial.on_fault, TrialConfig::OnFault::exit);
  EXPECT_EQ(shipped.trial.on_persist_failure, minimal.trial.on_persist_failure);
  EXPECT_EQ(minimal.trial.on_persist_failure, TrialConfig::OnPersistFailure::cont);
  EXPECT_EQ(shipped.bus.heartbeat_timeout, minimal.bus.heartbeat_timeout);
  EXPECT_EQ(shipped.bus.bring_up_timeout, minimal.bus.bring_up_timeout);
  EXPECT_EQ(shipped.bus.simulation.heartbeat_period, minimal.bus.simulation.heartbeat_period);
  EXPECT_EQ(shipped.realtime.priority, minimal.realtime.priority);
  EXPECT_EQ(shipped.realtime.cpu, minimal.realtime.cpu);
  EXPECT_EQ(shipped.realtime.lock_memory, minimal.realtime.lock_memory);
  EXPECT_EQ(shipped.logging.level, minimal.logging.level);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(shipped.axes[j].u_max, minimal.axes[j].u_max);
    EXPECT_EQ(shipped.axes[j].following_error_max, minimal.axes[j].following_error_max);
    EXPECT_EQ(shipped.axes[j].max_step, minimal.axes[j].max_step);
  }
}

TEST(ShippedConfig, DefaultDrivesAreThePaperScenariosPlants) {
  const DaemonConfig c = load_daemon_config(source("config/default.yaml"));
  const Scenario paper = builtin_scenario("paper");
  for (std::size_t j = 0; j < 2; ++j) {
    const auto& d = c.bus.simulation.axes[j];
    const auto& p = paper.axes[j].plant;
    EXPECT_EQ(d.name, p.name);
    EXPECT_EQ(d.node, c.axes[j].node);
    EXPECT_EQ(d.position_step, c.axes[j].position_step);
    EXPECT_EQ(d.command_step, c.axes[j].command_step);
    EXPECT_EQ(d.plant.tf.a(), p.tf.a());
    EXPECT_EQ(d.plant.tf.b(), p.tf.b());
    EXPECT_EQ(d.plant.x0, p.x0);
    EXPECT_EQ(d.plant.variation.wear, p.variation.wear);
    EXPECT_EQ(d.plant.variation.drift, p.variation.drift);
    EXPECT_EQ(d.plant.noise.measurement_std, p.noise.measurement_std);
    // The controller's model is the scenario's nominal one.
    EXPECT_EQ(c.axes[j].nominal.a, paper.axes[j].nominal.a);
    EXPECT_EQ(c.axes[j].nominal.b, paper.axes[j].nominal.b);
    EXPECT_EQ(c.axes[j].nominal.gamma, paper.axes[j].nominal.gamma);
  }
}

TEST(ShippedConfig, VcanMatchesTheDriveSimProcess) {
  const DaemonConfig c = load_daemon_config(source("config/vcan.yaml"));
  const drive::DriveSimFile sim = drive::load_drive_sim_config(source("config/drive-sim.yaml"));
  const Scenario paper = load_scenario(source("config/scenarios/paper.yaml"));
  EXPECT_EQ(c.bus.backend, BusBackend::socketcan);
  EXPECT_EQ(c.bus.interface, sim.interface);
  // The drive-sim's heartbeat must not time out in the daemon.
  EXPECT_GT(c.bus.heartbeat_timeout, sim.config.heartbeat_period);
  ASSERT_EQ(c.axes.size(), sim.config.axes.size());
  for (std::size_t j = 0; j < c.axes.size(); ++j) {
    const auto& d = sim.config.axes[j];
    EXPECT_EQ(c.axes[j].name, d.name);
    EXPECT_EQ(c.axes[j].node, d.node);
    EXPECT_EQ(c.axes[j].position_step, d.position_step);
    EXPECT_EQ(c.axes[j].command_step, d.command_step);
    EXPECT_EQ(c.axes[j].x0, d.plant.x0);
    const auto& nominal = paper.axes[static_cast<std::size_t>(d.plant_index)].nominal;
    EXPECT_EQ(c.axes[j].nominal.a, nominal.a);
    EXPECT_EQ(c.axes[j].nominal.b, nominal.b);
  }
  // Same controller as the in-process run: the offline and vcan runs compare like for like.
  EXPECT_EQ(learning_hash(c), learning_hash(load_daemon_config(source("config/default.yaml"))));
}

// dds.enabled: false creates no participant: the section's file need not exist (a controller
// without DDS files installed), while with DDS on the same file is refused (BrokenConfig's
// dds_missing_xml). The section's keys are still checked.
TEST(DaemonConfig, DdsOffIgnoresTheSectionsMissingFile) {
  const DaemonConfig off = load_text("dds: {enabled: false, config: nowhere.xml}\n");
  EXPECT_FALSE(off.dds.enabled);
  EXPECT_THROW(load_text("dds: {enabled: true, config: nowhere.xml}\n"), ConfigError);
  EXPECT_THROW(load_text("dds: {enabled: false, config: nowhere.xml, tracez: 1}\n"), ConfigError);
}

// The simulated tool's life: the paper's X axis (wear 0.01) has no gain left at trial 100; a
// run of up to 100 trials is accepted, the repetitive scenario has none, SocketCAN never.
TEST(DaemonConfig, TheSimulatedWearBoundsThePlannedTrials) {
  const DaemonConfig hundred = load_text("trial: {trials: 100}\n");
  const GainLifetime life = simulated_gain_lifetime(hundred);
  EXPECT_EQ(life.trial, 100);
  EXPECT_EQ(life.axis, "X");
  EXPECT_EQ(
      simulated_gain_lifetime(load_text("bus: {scenario: repetitive}\ntrial: {trials: 500}\n"))
          .trial,
      -1);
  EXPECT_EQ(simulated_gain_lifetime(load_text("trial: {trials: 0}\n")).trial, 100)
      << "until stopped is accepted (the daemon warns)";
}

// --- defaults and resolution -----------------------------------------------------------------

TEST(DaemonConfigDefaults, AFileWithNoSectionsIsThePaperOnTheSimulatedDrives) {
  const DaemonConfig c = load_text("machine_id: m\n");
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_EQ(c.axes[0].name, "X");
  EXPECT_EQ(c.axes[0].x0, 0.0);
  EXPECT_EQ(c.axes[1].name, "Y");
  EXPECT_EQ(c.axes[1].node, 2U);
  EXPECT_EQ(c.axes[1].x0, 0.02);
  EXPECT_EQ(c.bus.backend, BusBackend::simulated);
  EXPECT_EQ(c.bus.simulation.axes.size(), 2U);
  EXPECT_EQ(c.trial.reference.table().rows(), 201);
  EXPECT_EQ(c.state_dir, "/var/lib/akf-ilc");
  EXPECT_EQ(c.learning.predictor, PredictorKind::automatic);
}

TEST(DaemonConfigDefaults, SocketcanWithoutAxesUsesThePapersAxesAndModels) {
  const DaemonConfig c = load_text("bus: {backend: socketcan}\n");
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_EQ(c.bus.interface, "can0");
  EXPECT_EQ(c.axes[1].x0, 0.02);
  EXPECT_DOUBLE_EQ(c.axes[0].nominal.a[0], 0.9324);
  EXPECT_TRUE(c.bus.simulation.axes.empty());
}

TEST(DaemonConfigDefaults, ACsvReferenceSetsNAndResolvesAgainstTheFile) {
  TempDir dir;
  dir.write("ref.csv", "# three axes\nx,y,z\n0,0.02,0\n0.001,0.021,0.001\n0.002,0.022,0\n");
  const std::string path = dir.write("d.yaml", std::string(R"(bus: {backend: socketcan}
axes:
  - {name: X, node: 1, model: {numerator: [0.000691], denominator: [1, -0.9324]}}
  - {name: Y, node: 2, x0: 0.02, model: {numerator: [0.000980], denominator: [1, -0.9608]}}
  - {name: Z, node: 3, model: {numerator: [0.001, 0.0005], denominator: [1, -1.2, 0.35], na: 2}}
trial: {reference: ref.csv, period: 0.001}
)"));
  const DaemonConfig c = load_daemon_config(path);
  EXPECT_EQ(c.trial.samples, 2);
  EXPECT_EQ(c.trial.reference.axes(), 3);
  EXPECT_EQ(c.axes[2].nominal.na, 2);
  EXPECT_EQ(c.trial.reference_name, "ref.csv");
}

TEST(DaemonConfigDefaults, AScenarioFileRelativeToTheConfigAndItsSeed) {
  TempDir dir;
  dir.write("scn.yaml", read_file(source("config/scenarios/paper.yaml")));
  const std::string path =
      dir.write("d.yaml",
                "bus: {scenario: scn.yaml, seed: 9}\naxes:\n  - {name: Y, node: 5}\n"
                "trial: {reference: r.csv}\n");
  dir.write("r.csv", "0.02\n0.021\n0.022\n");
  const DaemonConfig c = load_daemon_config(path);
  ASSERT_EQ(c.bus.simulation.axes.size(), 1U);
  EXPECT_EQ(c.bus.simulation.axes[0].name, "Y");
  EXPECT_EQ(c.bus.simulation.axes[0].node, 5U);
  EXPECT_EQ(c.bus.simulation.axes[0].plant_index, 1);  // Y's noise stream, not X's
  EXPECT_EQ(c.bus.simulation.seed, 9U);
  EXPECT_EQ(c.axes[0].x0, 0.02);
}

TEST(DaemonConfigDefaults, ScenarioSectionsReadAlike) {
  // The same filter, state filter, predictor and divergence text in a scenario file and in the
  // daemon's learning section gives the same settings: the two readers stay in step.
  const std::string filter =
      "    alpha: 0.9\n    beta: 0.91\n    u_gate: 0.5\n    reps0: 2.0e-10\n    reps_min: 2.0e-14\n"
      "    qth_std_init: 4.0e-7\n    qth_std_min: 2.0e-7\n    qth_std_max: 2.0e-6\n"
      "    p0_std: 0.3\n    p0_offset_std: 2.0e-3\n    trial_std: 0.04\n"
      "    trial_offset_std: 2.0e-4\n";
  const std::string state_filter =
      "    alpha: 0.97\n    beta: 0.96\n    qx0: 5.0e-12\n    rx0: 26.0e-12\n"
      "    qx_min: 2.0e-13\n    rx_min: 2.0e-12\n    p0: 2.0e-10\n";
  const std::string predictor =
      "    acc_std: 4.0e-4\n    acc_offset_std: 2.0e-6\n    rate0_std: 0.02\n"
      "    rate0_offset_std: 2.0e-4\n    forgetting: 0.8\n    switch_on: 0.4\n"
      "    switch_off: 0.7\n    min_evidence: 4\n";
  const std::string divergence =
      "    enabled: false\n    worse_than_idle: 2.5\n    streak: 9\n    significance: 21\n";
  auto indent = [](const std::string& s) {
    std::string out;
    std::size_t start = 0;
    while (start < s.size()) {
      const auto end = s.find('\n', start);
      out += "  " + s.substr(start, end - start + 1);
      start = end + 1;
    }
    return out;
  };
  TempDir dir;
  const std::string scenario_path = dir.write(
      "s.yaml", "axes:\n  - {name: X}\n  - {name: Y}\nfilter:\n" + filter + "state_filter:\n" +
                    state_filter + "predictor:\n" + predictor + "divergence:\n" + divergence);
  const std::string daemon_path =
      dir.write("d.yaml", "learning:\n  filter:\n" + indent(filter) + "  state_filter:\n" +
                              indent(state_filter) + "  predictor_settings:\n" + indent(predictor) +
                              "  divergence:\n" + indent(divergence));
  const Scenario s = load_scenario(scenario_path);
  const LearningConfig l = load_daemon_config(daemon_path).learning;
  EXPECT_EQ(std::memcmp(&s.filter, &l.filter, sizeof s.filter), 0);
  EXPECT_EQ(std::memcmp(&s.state_filter, &l.state_filter, sizeof s.state_filter), 0);
  EXPECT_EQ(s.predictor.acc_std, l.predictor_config.acc_std);
  EXPECT_EQ(s.predictor.acc_offset_std, l.predictor_config.acc_offset_std);
  EXPECT_EQ(s.predictor.rate0_std, l.predictor_config.rate0_std);
  EXPECT_EQ(s.predictor.rate0_offset_std, l.predictor_config.rate0_offset_std);
  EXPECT_EQ(s.predictor.forgetting, l.predictor_config.forgetting);
  EXPECT_EQ(s.predictor.switch_on, l.predictor_config.switch_on);
  EXPECT_EQ(s.predictor.switch_off, l.predictor_config.switch_off);
  EXPECT_EQ(s.predictor.min_evidence, l.predictor_config.min_evidence);
  EXPECT_EQ(s.divergence.enabled, l.divergence.enabled);
  EXPECT_EQ(s.divergence.worse_than_idle, l.divergence.worse_than_idle);
  EXPECT_EQ(s.divergence.streak, l.divergence.streak);
  EXPECT_EQ(s.divergence.significance, l.divergence.significance);
  EXPECT_EQ(l.filter.alpha, 0.9);  // and they were read, not defaulted
  EXPECT_FALSE(l.divergence.enabled);
}

// --- broken files ----------------------------------------------------------------------------

namespace {

struct BrokenCase {
  const char* name;
  std::string yaml;
  std::string key;  ///< the ConfigError's key(), or for a ReferenceError a text in its message
  std::map<std::string, std::string> files{};  ///< other files next to the configuration
  bool reference_error = false;
  std::string also{};  ///< another text the message must contain
};

std::vector<BrokenCase> broken_cases() {
  const std::string sock = std::string("bus: {backend: socketcan}\n") + kSocketcanAxes;
  return {
      // unknown keys at every level
      {"unknown_top", "machine_id: m\ntrail: {samples: 3}\n", "trail"},
      {"unknown_bus", "bus:\n  backend: simulated\n  scenaro: paper\n", "bus.scenaro"},
      {"unknown_axis", "axes:\n  - {name: X, node: 1, speed: 3}\n  - {name: Y, node: 2}\n",
       "axes[0].speed"},
      {"unknown_model",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3], denominator: [1, -0.9], "
       "gain: 2}\n  - {name: Y, node: 2}\n",
       "axes[0].model.gain"},
      {"unknown_trial", "trial:\n  sample: 100\n", "trial.sample"},
      {"unknown_learning", "learning:\n  q: 10\n  predcitor: hold\n", "learning.predcitor"},
      {"unknown_filter", "learning:\n  filter:\n    alpah: 0.5\n", "learning.filter.alpah"},
      {"unknown_state_filter", "learning:\n  state_filter: {qx: 1}\n", "learning.state_filter.qx"},
      {"unknown_predictor_settings", "learning:\n  predictor_settings: {acc: 1}\n",
       "learning.predictor_settings.acc"},
      {"unknown_divergence", "learning:\n  divergence: {on: true}\n", "learning.divergence.on"},
      {"unknown_faults", "bus:\n  faults:\n    drop: 0.1\n", "bus.faults.drop"},
      {"unknown_emcy", "bus:\n  faults:\n    emcy: {trial: 1, nodes: 1}\n",
       "bus.faults.emcy.nodes"},
      {"unknown_glitch", "bus:\n  faults:\n    glitch: {trial: 1, at: 3}\n",
       "bus.faults.glitch.at"},
      {"unknown_realtime", "realtime:\n  prio: 50\n", "realtime.prio"},
      {"unknown_logging", "logging:\n  file: /tmp/x\n", "logging.file"},
      // missing required keys
      {"missing_node", "axes:\n  - {name: X}\n  - {name: Y, node: 2}\n", "axes[0].node"},
      {"missing_name", "axes:\n  - {name: X, node: 1}\n  - {node: 2}\n", "axes[1].name"},
      {"missing_model_socketcan",
       "bus: {backend: socketcan}\naxes:\n  - {name: X, node: 1}\n  - {name: Y, node: 2}\n",
       "axes[0].model"},
      {"missing_denominator",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3]}\n  - {name: Y, node: 2}\n",
       "axes[0].model.denominator"},
      {"empty_axes", "axes: []\n", "axes"},
      {"nine_axes",
       [] {
         std::string y = "bus: {backend: socketcan}\naxes:\n";
         for (int j = 1; j <= 9; ++j) {
           y += "  - {name: A" + std::to_string(j) + ", node: " + std::to_string(j) +
                ", model: {numerator: [1e-3], denominator: [1, -0.9]}}\n";
         }
         return y;
       }(),
       "axes",
       {},
       false,
       "at most 8"},
      // wrong types
      {"type_samples", "trial: {samples: many}\n", "trial.samples"},
      {"type_samples_fraction", "trial: {samples: 20.5}\n", "trial.samples"},
      {"type_axes", "axes: 5\n", "axes"},
      {"type_axis_entry", "axes:\n  - X\n  - Y\n", "axes[0]"},
      {"type_bus", "bus: simulated\n", "bus"},
      {"type_lock_memory", "realtime: {lock_memory: maybe}\n", "realtime.lock_memory"},
      {"type_numerator",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: fast, denominator: [1, -0.9]}\n"
       "  - {name: Y, node: 2}\n",
       "axes[0].model.numerator"},
      {"type_machine_id", "machine_id: [a, b]\n", "machine_id"},
      {"type_learning", "learning: 3\n", "learning"},
      // NaN, inf, huge
      {"nan_q", "learning: {q: .nan}\n", "learning.q"},
      {"inf_period", "trial: {period: .inf}\n", "trial.period"},
      {"nan_coefficient",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [.nan], denominator: [1, -0.9]}\n"
       "  - {name: Y, node: 2}\n",
       "axes[0].model.numerator"},
      {"huge_u_max", "axes:\n  - {name: X, node: 1, u_max: 1e300}\n  - {name: Y, node: 2}\n",
       "axes[0].u_max"},
      {"u_max_beyond_int32",
       "axes:\n  - {name: X, node: 1, u_max: 1e5, command_step: 1e-5}\n  - {name: Y, node: 2}\n",
       "axes[0].u_max"},
      {"huge_samples", "trial: {samples: 1e20}\n", "trial.samples"},
      {"huge_trials", "trial: {trials: 99999999999999999999}\n", "trial.trials"},
      {"huge_rho", "learning: {rho: 1e200}\n", "learning.rho"},
      // periods and timeouts
      {"negative_period", "trial: {period: -0.01}\n", "trial.period"},
      {"zero_period", "trial: {period: 0}\n", "trial.period"},
      {"too_short_period", "trial: {period: 5e-5}\n", "trial.period"},
      {"too_long_period", "trial: {period: 2}\n", "trial.period"},
      {"negative_heartbeat_timeout", "bus: {heartbeat_timeout: -1}\n", "bus.heartbeat_timeout"},
      {"heartbeat_timeout_below_period", "bus: {heartbeat_timeout: 0.1, heartbeat_period: 0.2}\n",
       "bus.heartbeat_timeout"},
      {"zero_bring_up_timeout", "bus: {bring_up_timeout: 0}\n", "bus.bring_up_timeout"},
      {"zero_learning_timeout", "trial: {learning_timeout: 0}\n", "trial.learning_timeout"},
      // N, trials, fractions
      {"zero_samples", "trial: {samples: 0}\n", "trial.samples"},
      {"negative_trials", "trial: {trials: -1}\n", "trial.trials"},
      {"bad_fraction_one", "trial: {max_bad_fraction: 1}\n", "trial.max_bad_fraction"},
      {"min_update_fraction", "learning: {min_update_fraction: 1.5}\n",
       "learning.min_update_fraction"},
      // axes
      {"duplicate_node", "axes:\n  - {name: X, node: 1}\n  - {name: Y, node: 1}\n", "axes[1].node"},
      {"duplicate_name",
       "bus: {backend: socketcan}\naxes:\n"
       "  - {name: X, node: 1, model: {numerator: [1e-3], denominator: [1, -0.9]}}\n"
       "  - {name: X, node: 2, model: {numerator: [1e-3], denominator: [1, -0.9]}}\n",
       "axes[1].name"},
      {"node_zero", "axes:\n  - {name: X, node: 0}\n  - {name: Y, node: 2}\n", "axes[0].node"},
      {"node_128", "axes:\n  - {name: X, node: 128}\n  - {name: Y, node: 2}\n", "axes[0].node"},
      {"bad_axis_name", "axes:\n  - {name: 'X axis', node: 1}\n  - {name: Y, node: 2}\n",
       "axes[0].name"},
      {"zero_position_step",
       "axes:\n  - {name: X, node: 1, position_step: 0}\n  - {name: Y, node: 2}\n",
       "axes[0].position_step"},
      {"negative_command_step",
       "axes:\n  - {name: X, node: 1, command_step: -1e-5}\n  - {name: Y, node: 2}\n",
       "axes[0].command_step"},
      {"negative_following_error",
       "axes:\n  - {name: X, node: 1, following_error_max: -0.1}\n  - {name: Y, node: 2}\n",
       "axes[0].following_error_max"},
      {"zero_u_max", "axes:\n  - {name: X, node: 1, u_max: 0}\n  - {name: Y, node: 2}\n",
       "axes[0].u_max"},
      {"max_step_below_reference",
       "axes:\n  - {name: X, node: 1, max_step: 0.001}\n  - {name: Y, node: 2}\n",
       "axes[0].max_step"},
      {"position_step_too_fine",
       "axes:\n  - {name: X, node: 1, position_step: 1e-12}\n  - {name: Y, node: 2}\n",
       "axes[0].position_step",
       {},
       false,
       "INTEGER32"},
      {"x0_differs_from_scenario",
       "axes:\n  - {name: X, node: 1}\n  - {name: Y, node: 2, x0: 0}\n",
       "axes[1].x0",
       {},
       false,
       "0.02"},
      {"x0_far_from_reference_start",
       sock + "  - {name: Z, node: 3, x0: 0.5, model: {numerator: [1e-3], denominator: [1, -0.9]}}"
              "\ntrial: {reference: r.csv}\n",
       "axes[2].x0",
       {{"r.csv", "0,0.02,0\n0,0.02,0\n"}}},
      {"axis_not_in_scenario",
       "axes:\n  - {name: Z, node: 1}\n  - {name: Y, node: 2}\n",
       "axes[0].name",
       {},
       false,
       "no axis 'Z'"},
      // models
      {"unstable_model",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3], denominator: [1, -1.2]}\n"
       "  - {name: Y, node: 2}\n",
       "axes[0].model.denominator",
       {},
       false,
       "unstable"},
      {"model_wrong_degree",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3, 1], denominator: [1, -0.9]}"
       "\n  - {name: Y, node: 2}\n",
       "axes[0].model.numerator"},
      {"model_na_zero",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3], denominator: [1, -0.9], "
       "na: 0}\n  - {name: Y, node: 2}\n",
       "axes[0].model.na"},
      {"model_nb_below_order",
       "axes:\n  - name: X\n    node: 1\n    model: {numerator: [1e-3, 1e-4], denominator: [1, "
       "-1.2, 0.35], nb: 1}\n  - {name: Y, node: 2}\n",
       "axes[0].model.nb"},
      // learning
      {"alpha_one", "learning:\n  filter: {alpha: 1}\n", "learning.filter.alpha"},
      {"beta_zero", "learning:\n  state_filter: {beta: 0}\n", "learning.state_filter.beta"},
      {"qth_max_below_min", "learning:\n  filter: {qth_std_min: 1e-6, qth_std_max: 1e-7}\n",
       "learning.filter.qth_std_max"},
      {"unknown_predictor", "learning: {predictor: magic}\n", "learning.predictor"},
      {"unknown_solver", "learning: {solver: lu}\n", "learning.solver"},
      {"negative_q", "learning: {q: -1}\n", "learning.q"},
      // bus
      {"unknown_backend", "bus: {backend: ethercat}\n", "bus.backend"},
      {"socketcan_with_scenario", "bus: {backend: socketcan, scenario: paper}\n", "bus.scenario"},
      {"socketcan_with_faults", "bus:\n  backend: socketcan\n  faults: {drop_fraction: 0.1}\n",
       "bus.faults"},
      {"simulated_with_interface", "bus: {interface: can0}\n", "bus.interface"},
      {"bad_interface", "bus: {backend: socketcan, interface: 'a-very-long-interface-name'}\n",
       "bus.interface"},
      {"missing_scenario_file",
       "bus: {scenario: nowhere.yaml}\n",
       "bus.scenario",
       {},
       false,
       "nowhere.yaml"},
      {"drop_fraction_one", "bus:\n  faults: {drop_fraction: 1}\n", "bus.faults.drop_fraction"},
      {"emcy_node_not_an_axis", "bus:\n  faults:\n    emcy: {trial: 3, node: 9}\n",
       "bus.faults.emcy.node"},
      {"glitch_sample_beyond_n", "bus:\n  faults:\n    glitch: {trial: 3, sample: 500}\n",
       "bus.faults.glitch.sample"},
      // reference
      {"paper_reference_three_axes",
       "bus: {backend: socketcan}\naxes:\n"
       "  - {name: X, node: 1, model: {numerator: [1e-3], denominator: [1, -0.9]}}\n"
       "  - {name: Y, node: 2, x0: 0.02, model: {numerator: [1e-3], denominator: [1, -0.9]}}\n"
       "  - {name: Z, node: 3, model: {numerator: [1e-3], denominator: [1, -0.9]}}\n"
       "trial: {reference: paper}\n",
       "trial.reference"},
      {"samples_differ_from_csv",
       "trial: {samples: 5, reference: r.csv}\n",
       "trial.samples",
       {{"r.csv", "0,0.02\n0,0.02\n0,0.02\n"}}},
      {"empty_reference", "trial: {reference: ''}\n", "trial.reference"},
      // real-time, logging, state, identity
      {"priority_zero", "realtime: {priority: 0}\n", "realtime.priority"},
      {"priority_100", "realtime: {priority: 100}\n", "realtime.priority"},
      {"cpu_minus_two", "realtime: {cpu: -2}\n", "realtime.cpu"},
      {"log_level", "logging: {level: verbose}\n", "logging.level"},
      {"empty_state_dir", "state_dir: ''\n", "state_dir"},
      {"machine_id_spaces", "machine_id: 'gantry one'\n", "machine_id"},
      {"when_done_bad", "trial: {when_done: stay}\n", "trial.when_done"},
      {"on_fault_bad", "trial: {on_fault: retry}\n", "trial.on_fault"},
      {"on_persist_failure_bad", "trial: {on_persist_failure: stop}\n", "trial.on_persist_failure"},
      // waiting in Fault with no way to send reset-fault
      {"on_fault_wait_without_dds", "trial: {on_fault: wait}\ndds: {enabled: false}\n",
       "trial.on_fault"},
      // the paper's simulated X axis wears 1 % per trial: no gain left at trial 100
      {"trials_beyond_the_simulated_wear", "trial: {trials: 101}\n", "trial.trials"},
      // learning weights: rho or a learning bandwidth below Nyquist (50 Hz at the default 100 Hz)
      {"rho_and_bandwidth",
       "learning: {rho: 1e-3, bandwidth_hz: 10}\n",
       "learning.bandwidth_hz",
       {},
       false,
       "not both"},
      {"bandwidth_at_nyquist",
       "learning: {bandwidth_hz: 50}\n",
       "learning.bandwidth_hz",
       {},
       false,
       "Nyquist"},
      {"bandwidth_zero", "learning: {bandwidth_hz: 0}\n", "learning.bandwidth_hz"},
      // dds
      {"dds_domain_negative", "dds: {domain_id: -1}\n", "dds.domain_id"},
      {"dds_domain_too_big", "dds: {domain_id: 233}\n", "dds.domain_id"},
      {"dds_missing_xml", "dds: {config: nowhere.xml}\n", "dds.config"},
      {"dds_enabled_not_bool", "dds: {enabled: sometimes}\n", "dds.enabled"},
      {"dds_stats_period_zero", "dds: {stats_period: 0}\n", "dds.stats_period"},
      {"dds_unknown_key", "dds: {domain: 3}\n", "dds.domain"},
      // reference CSV problems: ReferenceError naming the key and the CSV's file and line
      {"unreadable_csv",
       "trial: {reference: missing.csv}\n",
       "trial.reference",
       {},
       true,
       "missing.csv"},
      {"bad_csv_line",
       "trial:\n  reference: r.csv\n",
       "trial.reference",
       {{"r.csv", "x,y\n0,0.02\n0.1,oops\n"}},
       true,
       "r.csv:3"},
      {"csv_column_count",
       "trial:\n  reference: r.csv\n",
       "trial.reference",
       {{"r.csv", "0,0.02,1\n0,0.02,1\n"}},
       true,
       "r.csv:1"},
      {"csv_single_row",
       "trial:\n  reference: r.csv\n",
       "trial.reference",
       {{"r.csv", "0,0.02\n"}},
       true,
       "r.csv"},
  };
}

}  // namespace

TEST(BrokenConfig, EachNamesTheKeyAndLine) {
  const auto cases = broken_cases();
  ASSERT_GE(cases.size(), 20U);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    TempDir dir;
    for (const auto& [name, text] : c.files) dir.write(name, text);
    const std::string path = dir.write("daemon.yaml", c.yaml);
    try {
      (void)load_daemon_config(path);
      ADD_FAILURE() << "loaded without an error";
    } catch (const ConfigError& e) {
      EXPECT_FALSE(c.reference_error) << "ConfigError instead of ReferenceError: " << e.what();
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_GT(e.line(), 0) << e.what();
      EXPECT_EQ(e.file(), path) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.also), std::string::npos) << e.what();
    } catch (const ReferenceError& e) {
      EXPECT_TRUE(c.reference_error) << "ReferenceError instead of ConfigError: " << e.what();
      const std::string what = e.what();
      EXPECT_NE(what.find(path + ":"), std::string::npos) << what;
      EXPECT_NE(what.find(c.key), std::string::npos) << what;
      EXPECT_NE(what.find(c.also), std::string::npos) << what;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "unexpected exception: " << e.what();
    }
  }
}

TEST(BrokenConfig, InvalidYamlAndUnreadableFilesNameTheFile) {
  TempDir dir;
  const std::string bad = dir.write("bad.yaml", "trial:\n  samples: [1, 2\n");
  try {
    (void)load_daemon_config(bad);
    ADD_FAILURE() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), bad);
    EXPECT_GT(e.line(), 0) << e.what();
  }
  EXPECT_THROW((void)load_daemon_config((dir.path() / "absent.yaml").string()), ConfigError);
  EXPECT_THROW((void)load_daemon_config(dir.write("list.yaml", "- a\n- b\n")), ConfigError);
}

// Found by tests/fuzz: looking up the line of an error, the reader converted every key of the
// mapping to a string, and yaml-cpp's "bad conversion" for a key that is a list replaced the
// ConfigError (akf-ilcd exited 1 instead of 2, naming no key).
TEST(BrokenConfig, AKeyThatIsNotAScalarHidesNoError) {
  TempDir dir;
  const std::string path = dir.write("daemon.yaml", "trial:\n  ? [x, y]\n  : 1\n  samples: foo\n");
  try {
    (void)load_daemon_config(path);
    ADD_FAILURE() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "trial.samples") << e.what();
    EXPECT_EQ(e.line(), 4) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
  }
  // Alone, such a key is an unknown key like any other.
  const std::string alone = dir.write("alone.yaml", "? {a: 1}\n: 2\n");
  try {
    (void)load_daemon_config(alone);
    ADD_FAILURE() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 1) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
  }
}

TEST(BrokenConfig, AnErrorInTheScenarioNamesTheScenarioFile) {
  TempDir dir;
  const std::string scenario = dir.write("s.yaml", "axes:\n  - {name: X, colour: red}\n");
  try {
    (void)load_daemon_config(dir.write("d.yaml", "bus: {scenario: s.yaml}\n"));
    ADD_FAILURE() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), scenario);
    EXPECT_EQ(e.key(), "axes[0].colour");
    EXPECT_GT(e.line(), 0);
  }
}

// --- the learning hash -----------------------------------------------------------------------

namespace {
const std::string kBase = R"(machine_id: gantry-1
state_dir: /var/lib/akf-ilc
axes:
  - {name: X, node: 1, max_step: 0.05}
  - {name: Y, node: 2, max_step: 0.05}
bus:
  faults: {drop_fraction: 0}
trial: {samples: 200, trials: 50}
learning: {q: 1000}
realtime: {priority: 80}
logging: {level: info}
)";
}  // namespace

TEST(LearningHash, IsStableAndChangesWithWhatTheLearnedStateDependsOn) {
  const std::uint64_t base = hash_of(kBase);
  EXPECT_EQ(base, hash_of(kBase));
  EXPECT_NE(base, hash_of(replaced(kBase, "q: 1000", "q: 1001")));
  EXPECT_NE(base, hash_of(replaced(kBase, "q: 1000", "q: 1000, rho: 2e-3")));
  EXPECT_NE(base, hash_of(replaced(kBase, "q: 1000", "q: 1000, bandwidth_hz: 10")));
  EXPECT_NE(base, hash_of(replaced(kBase, "samples: 200", "samples: 100")));
  EXPECT_NE(base, hash_of(replaced(kBase, "q: 1000", "q: 1000, predictor: hold")));
  EXPECT_NE(base, hash_of(replaced(kBase, "q: 1000", "q: 1000, filter: {alpha: 0.9}")));
  EXPECT_NE(base, hash_of(replaced(kBase, "{name: X, node: 1,", "{name: X, node: 3,")));
  EXPECT_NE(base, hash_of(replaced(kBase, "trial: {", "trial: {period: 0.001, ")));
  EXPECT_NE(base, hash_of(replaced(kBase, "{name: X, node: 1,",
                                   "{name: X, node: 1, position_step: 2e-6,")));
  EXPECT_NE(base, hash_of(replaced(kBase, "{name: X, node: 1, max_step: 0.05}",
                                   "{name: X, node: 1, max_step: 0.05, model: {numerator: "
                                   "[0.0007], denominator: [1, -0.9324]}}")));
  // The within-trial correction shapes the applied input the law learns from (spec section 9).
  const std::uint64_t inverse =
      hash_of(replaced(kBase, "q: 1000", "q: 1000, within_trial: {mode: inverse}"));
  EXPECT_NE(base, inverse);
  EXPECT_NE(inverse, hash_of(replaced(kBase, "q: 1000",
                                      "q: 1000, within_trial: {mode: inverse, gain: 0.5}")));
  EXPECT_NE(inverse, hash_of(replaced(kBase, "q: 1000",
                                      "q: 1000, within_trial: {mode: inverse, filter_cutoff: 5}")));
  EXPECT_NE(inverse, hash_of(replaced(
                         replaced(kBase, "q: 1000", "q: 1000, within_trial: {mode: inverse}"),
                         "{name: X, node: 1,", "{name: X, node: 1, within_trial: {clip: 0.1},")));
  // Off, its settings never reach the learning: they may change without a reset.
  EXPECT_EQ(base, hash_of(replaced(kBase, "q: 1000", "q: 1000, within_trial: {gain: 0.5}")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "{name: X, node: 1,",
                                   "{name: X, node: 1, within_trial: {clip: 0.1},")));
}

TEST(WithinTrialConfig, AnAxisBlockOverridesTheLearningSection) {
  TempDir dir;
  const DaemonConfig c = load_daemon_config(dir.write(
      "a.yaml",
      replaced(replaced(kBase, "q: 1000", "q: 1000, within_trial: {mode: inverse, gain: 0.4}"),
               "{name: X, node: 1,", "{name: X, node: 1, within_trial: {mode: off},")));
  EXPECT_EQ(c.learning.within_trial.mode, WithinTrialMode::inverse);
  EXPECT_EQ(c.axes[0].within_trial.mode, WithinTrialMode::off);
  EXPECT_DOUBLE_EQ(c.axes[0].within_trial.gain, 0.4);  // the rest from the learning section
  EXPECT_EQ(c.axes[1].within_trial.mode, WithinTrialMode::inverse);
  EXPECT_THROW(load_daemon_config(dir.write(
                   "b.yaml", replaced(kBase, "q: 1000", "q: 1000, within_trial: {gain: 1.5}"))),
               ConfigError);
  EXPECT_THROW(load_daemon_config(dir.write(
                   "c.yaml", replaced(kBase, "q: 1000", "q: 1000, within_trial: {mode: pid}"))),
               ConfigError);
}

TEST(LearningHash, ChangesWithTheAxisOrder) {
  // The same two axes listed the other way round: the reference's columns, and so the learned
  // inputs, now belong to the other axis.
  const std::string yx = replaced(
      kBase, "  - {name: X, node: 1, max_step: 0.05}\n  - {name: Y, node: 2, max_step: 0.05}\n",
      "  - {name: Y, node: 2, max_step: 0.05}\n  - {name: X, node: 1, max_step: 0.05}\n");
  EXPECT_NE(hash_of(kBase), hash_of(yx));
}

TEST(LearningHash, CoversTheReferenceSamplesNotItsName) {
  TempDir dir;
  dir.write("same.csv", paper_csv(200));
  dir.write("edited.csv", paper_csv(200, 100, 1e-6));  // one sample moved by 1 um
  const std::uint64_t paper = learning_hash(load_daemon_config(dir.write("a.yaml", kBase)));
  const std::string with_csv = replaced(kBase, "samples: 200", "reference: same.csv");
  const std::string with_edit = replaced(kBase, "samples: 200", "reference: edited.csv");
  EXPECT_EQ(paper, learning_hash(load_daemon_config(dir.write("b.yaml", with_csv))));
  EXPECT_NE(paper, learning_hash(load_daemon_config(dir.write("c.yaml", with_edit))));
}

TEST(LearningHash, IgnoresWhatMayChangeBetweenRuns) {
  const std::uint64_t base = hash_of(kBase);
  EXPECT_EQ(base, hash_of(replaced(kBase, "trials: 50", "trials: 0")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "state_dir: /var/lib/akf-ilc", "state_dir: /tmp/s")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "level: info", "level: debug")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "priority: 80", "priority: 10, cpu: 1")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "machine_id: gantry-1", "machine_id: gantry-2")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "drop_fraction: 0", "drop_fraction: 0.2")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "bus:\n", "bus:\n  seed: 7\n  heartbeat_timeout: 1\n")));
  EXPECT_EQ(base, hash_of(replaced(kBase, "trials: 50", "trials: 50, max_bad_fraction: 0.2")));
  // How a failed write is handled changes nothing that is learned.
  const std::string paused = replaced(kBase, "trials: 50", "trials: 50, on_persist_failure: pause");
  EXPECT_EQ(load_text(paused).trial.on_persist_failure, TrialConfig::OnPersistFailure::pause);
  EXPECT_EQ(base, hash_of(paused));
  // Safety limits may be tightened without discarding what was learned.
  EXPECT_EQ(base, hash_of(replaced(kBase, "{name: X, node: 1, max_step: 0.05}",
                                   "{name: X, node: 1, max_step: 0.05, u_max: 10, "
                                   "following_error_max: 0.01}")));
  // The bus interface: the same machine on another CAN port.
  const std::string sock =
      std::string("bus: {backend: socketcan, interface: can0}\n") + kSocketcanAxes;
  EXPECT_EQ(hash_of(sock), hash_of(replaced(sock, "interface: can0", "interface: can1")));
}

// --- EDS files (axes[].eds) --------------------------------------------------------------------

namespace {

// config/vcan.yaml with its axes' EDS replaced by a copy of the shipped one with `from` -> `to`.
std::string vcan_with_eds(TempDir& dir, const std::string& from, const std::string& to) {
  std::ifstream in(std::string(AKFILC_SOURCE_DIR) + "/config/eds/akf-ilc-drive-sim.eds");
  std::stringstream eds;
  eds << in.rdbuf();
  std::string text = eds.str();
  if (!from.empty()) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const std::string eds_path = dir.write("drive.eds", text);
  std::ifstream vin(std::string(AKFILC_SOURCE_DIR) + "/config/vcan.yaml");
  std::stringstream v;
  v << vin.rdbuf();
  std::string yaml = v.str();
  for (std::size_t at; (at = yaml.find("eds/akf-ilc-drive-sim.eds")) != std::string::npos;)
    yaml.replace(at, std::string("eds/akf-ilc-drive-sim.eds").size(), eds_path);
  const std::string dds = "config: dds/loopback.xml";
  yaml.replace(yaml.find(dds), dds.size(),
               "config: " + std::string(AKFILC_SOURCE_DIR) + "/config/dds/loopback.xml");
  return dir.write("vcan.yaml", yaml);
}

}  // namespace

TEST(EdsConfig, TheShippedVcanConfigurationPassesItsEds) {
  const DaemonConfig c = load_daemon_config(std::string(AKFILC_SOURCE_DIR) + "/config/vcan.yaml");
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_NE(c.axes[0].eds.find("config/eds/akf-ilc-drive-sim.eds"), std::string::npos);
  EXPECT_EQ(c.axes[1].identity.vendor_id, 0x00000A1FU) << "hex in YAML";
}

TEST(EdsConfig, ABrokenEdsFailsNamingTheFileTheObjectAndWhatIsWrong) {
  struct Case {
    std::string from, to, problem;
  };
  const std::vector<Case> cases = {
      {"[1017]\nParameterName=Producer heartbeat time", "[1019]\nParameterName=x",
       "0x1017:00 (heartbeat producer time): not in the EDS; akf-ilcd writes it"},
      {"ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0002",
       "ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0005",
       "0x60C2:02 (interpolation time index): DataType is UNSIGNED8 (0x0005), akf-ilcd writes "
       "INTEGER8 (0x0002)"},
      {"ParameterName=COB-ID used by TPDO\nObjectType=0x7\nDataType=0x0007\nAccessType=rw",
       "ParameterName=COB-ID used by TPDO\nObjectType=0x7\nDataType=0x0007\nAccessType=const",
       "0x1800:01 (TPDO1 COB-ID): AccessType is const; akf-ilcd writes it"},
      {"VendorNumber=0x00000A1F", "VendorNumber=0x00000B00",
       "[DeviceInfo] VendorNumber differs from identity.vendor_id"},
      {"[1017]", "[1017", "INI syntax error"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.problem);
    TempDir dir;
    const std::string path = vcan_with_eds(dir, c.from, c.to);
    try {
      (void)load_daemon_config(path);
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.key(), "axes[0].eds") << what;
      EXPECT_NE(what.find((dir.path() / "drive.eds").string()), std::string::npos) << what;
      EXPECT_NE(what.find(c.problem), std::string::npos) << what;
    }
  }
}

TEST(EdsConfig, SdoWritesAreCheckedAgainstTheTypeAndTheObjectsAkfIlcdOwns) {
  TempDir dir;
  const std::string base = vcan_with_eds(dir, "", "");
  std::ifstream in(base);
  std::stringstream s;
  s << in.rdbuf();
  const auto with = [&](const std::string& sdo) {
    std::string yaml = s.str();
    const std::string anchor = "    identity: {vendor_id: 0x00000A1F, product_code: 0x00000402}  #";
    yaml.replace(yaml.find(anchor), 0, "    sdo: " + sdo + "\n");
    return dir.write("sdo.yaml", yaml);
  };
  const DaemonConfig ok =
      load_daemon_config(with("[{index: 0x6065, type: u32, value: 2000}, {index: 0x6072, type: "
                              "UNSIGNED16, value: 900}]"));
  ASSERT_EQ(ok.axes[0].sdo.size(), 2U);
  EXPECT_EQ(ok.axes[0].sdo[1].size, 2);
  EXPECT_EQ(ok.axes[0].sdo[1].data_type, 0x0006);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"[{index: 0x6072, type: u16, value: 70000}]", "axes[0].sdo[0].value"},
      {"[{index: 0x6072, type: u64, value: 1}]", "axes[0].sdo[0].type"},
      {"[{index: 0x1017, type: u16, value: 50}]", "axes[0].sdo[0].index"},
      {"[{index: 0x6072, value: 1}]", "axes[0].sdo[0].type"},
      // Within the type but beyond the EDS's HighLimit of 0x6072 (3000).
      {"[{index: 0x6072, type: u16, value: 4000}]", "axes[0].eds"},
      // The EDS says 0x6065 is UNSIGNED32.
      {"[{index: 0x6065, type: i16, value: 5}]", "axes[0].eds"},
  };
  for (const auto& [sdo, key] : bad) {
    SCOPED_TRACE(sdo);
    try {
      (void)load_daemon_config(with(sdo));
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
}
