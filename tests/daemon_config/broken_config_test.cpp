// A corpus of broken daemon configurations: each names the offending file, key and line.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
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

// The broken files: unknown keys, missing required keys, wrong types.
std::vector<BrokenCase> broken_keys_and_types() {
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
  };
}

// The broken files: non-finite and out-of-range numbers, periods, timeouts, counts.
std::vector<BrokenCase> broken_numbers() {
  return {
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
  };
}

// The broken files: axes and their models.
std::vector<BrokenCase> broken_axes() {
  const std::string sock = std::string("bus: {backend: socketcan}\n") + kSocketcanAxes;
  return {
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
  };
}

// The broken files: learning, bus, reference, real-time, logging, state, identity, DDS.
std::vector<BrokenCase> broken_sections() {
  return {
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
  };
}

// The broken files: reference CSV problems.
std::vector<BrokenCase> broken_references() {
  return {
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

std::vector<BrokenCase> broken_cases() {
  std::vector<BrokenCase> all;
  for (auto* group : {&broken_keys_and_types, &broken_numbers, &broken_axes, &broken_sections,
                      &broken_references}) {
    auto cases = group();
    all.insert(all.end(), std::make_move_iterator(cases.begin()),
               std::make_move_iterator(cases.end()));
  }
  return all;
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
