// The daemon's configuration: the shipped files load and agree with the files they must match
// (drive-sim.yaml, the paper scenario), the defaults resolve, and the learning hash covers
// exactly what the learned state depends on.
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

#include "config_test_support.hpp"
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc::daemon::config_test;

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
  // The structure check's limit: (0, 2], 2 accepting any data.
  EXPECT_THROW(load_daemon_config(dir.write("d.yaml", replaced(kBase, "q: 1000",
                                                               "q: 1000, within_trial: "
                                                               "{structure_limit: 0}"))),
               ConfigError);
  const DaemonConfig e = load_daemon_config(dir.write(
      "e.yaml", replaced(kBase, "q: 1000", "q: 1000, within_trial: {structure_limit: 2}")));
  EXPECT_DOUBLE_EQ(e.axes[0].within_trial.structure_limit, 2.0);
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
