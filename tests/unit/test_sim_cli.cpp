// akf-ilc-sim as a user runs it: bad scenario files stop it with exit status 2, a message that
// names the file, line and key, and nothing written; a good one writes the CSV files.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <sys/wait.h>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace {

struct Result {
  int status = -1;
  std::string output;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(AKFILC_SIM_PATH) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  Result r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.output += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string paper_text() {
  std::ifstream in(std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/paper.yaml");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// ", 0" n times: the tail of a long coefficient list.
std::string zeros(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += ", 0";
  return s;
}

struct BadCase {
  const char* name;
  std::string text;
  const char* key;  // what the message must name
  int line;         // the line it must name (0: any)
};

}  // namespace

TEST(SimCli, BadScenarioFilesExitTwoNamingFileLineAndKey) {
  const std::string good = paper_text();
  const std::vector<BadCase> cases = {
      {"unknown_key", replace(good, "seed: 1\n", "seed: 1\nsede: 2\n"), "sede", 6},
      {"wrong_type", replace(good, "  q: 1000 ", "  q: lots "), "learning.q", 0},
      {"alpha_range", good + "filter:\n  alpha: 1.5\n", "filter.alpha", 0},
      {"unstable_plant", replace(good, "[1, -0.9324]", "[1, -1.02]"), "axes[0].plant.denominator",
       0},
      {"wear_to_zero", replace(good, "      wear: 0.01 ", "      wear: 0.05 "),
       "axes[0].variation.wear", 0},
      {"bad_solver", replace(good, "solver: riccati", "solver: magic"), "learning.solver", 0},
      {"nested_unknown", replace(good, "      drift: 5.0e-5 ", "      drfit: 5.0e-5 "),
       "axes[0].variation.drfit", 0},
      {"negative_period", replace(good, "period: 0.01 ", "period: -0.01 "), "trial.period", 0},
      {"zero_samples", replace(good, "samples: 200 ", "samples: 0 "), "trial.samples", 0},
      {"bad_yaml", replace(good, "trials: 50", "trials: [50"), "", 0},
      {"duplicate_axis", replace(good, "  - name: Y", "  - name: X"), "axes[1].name", 0},
      {"bad_orders", replace(good, "model: {na: 1, nb: 1}", "model: {na: 7, nb: 1}"),
       "axes[0].model.na", 0},
      // Found by tests/fuzz: a key that is not a scalar made the reader throw yaml-cpp's "bad
      // conversion" (exit 1, no key) while it looked up the line of another key's error.
      {"non_scalar_key", "? [a, b]\n: 1\n" + replace(good, "trials: 50", "trials: many"), "trials",
       6},
      // Found by tests/fuzz: the poles of a plant of order 2000 took minutes to find.
      {"plant_order",
       replace(replace(good, "[0.000691]", "[0.000691" + zeros(1999) + "]"), "[1, -0.9324]",
               "[1" + zeros(2000) + "]"),
       "axes[0].plant.denominator", 0},
  };
  for (const auto& c : cases) {
    const fs::path dir = fs::path(::testing::TempDir()) / ("akf_cli_" + std::string(c.name));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const fs::path file = dir / "scenario.yaml";
    std::ofstream(file) << c.text;
    const fs::path out = dir / "out";
    const Result r = run(file.string() + " --out " + out.string() + " --quiet");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(file.string() + ":"), std::string::npos) << c.name << ": " << r.output;
    if (c.line > 0) {
      EXPECT_NE(r.output.find(file.string() + ":" + std::to_string(c.line) + ":"),
                std::string::npos)
          << c.name << ": " << r.output;
    } else {
      EXPECT_TRUE(std::regex_search(r.output, std::regex(":[0-9]+: ")))
          << c.name << ": " << r.output;
    }
    EXPECT_NE(r.output.find(c.key), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.name << ": nothing may be written";
  }
}

TEST(SimCli, BadReferenceCsvNamesItsLine) {
  const fs::path dir = fs::path(::testing::TempDir()) / "akf_cli_csv";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "ref.csv") << "x,y\n0,0.02\n0.1,oops\n";
  std::ofstream(dir / "s.yaml") << replace(paper_text(), "reference: paper ",
                                           "reference: ref.csv ");
  const Result r = run((dir / "s.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("ref.csv:3:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(SimCli, BadCommandLine) {
  const std::string scenario = std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/paper.yaml";
  EXPECT_EQ(run(scenario).status, 2);  // no --out
  EXPECT_EQ(run(scenario + " --out /tmp/x --methods pid,nonsense").status, 2);
  EXPECT_EQ(run(scenario + " --out /tmp/x --trials zero").status, 2);
  EXPECT_EQ(run("/nonexistent.yaml --out /tmp/x").status, 2);
  const Result mode = run(scenario + " --out /tmp/x --within-trial sometimes");
  EXPECT_EQ(mode.status, 2);
  EXPECT_NE(mode.output.find("sometimes"), std::string::npos) << mode.output;
}

TEST(SimCli, ASweepOfQIsRefusedWhereTheLearningBandwidthFixesRhoOverQ) {
  const fs::path dir = fs::path(::testing::TempDir()) / "akf_cli_sweep_bw";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.yaml") << replace(paper_text(), "rho: 1.0e-3", "bandwidth_hz: 10");
  const Result r = run((dir / "s.yaml").string() + " --out " + (dir / "out").string() +
                       " --sweep 10,1000 --trials 2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bandwidth_hz"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "sweep.csv"));
}

TEST(SimCli, WithinTrialOverridesTheScenarioForAuto) {
  // akf-auto with --within-trial inverse is akf-auto-wt; with off on a scenario that turns the
  // correction on, it is akf-auto of the scenario without it.
  const fs::path out = fs::path(::testing::TempDir()) / "akf_cli_wt";
  const std::string paper = std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/paper.yaml";
  const auto steady = [&](const std::string& args, const std::string& method) {
    fs::remove_all(out);
    const Result r = run(args + " --out " + out.string() + " --trials 8 --quiet");
    EXPECT_EQ(r.status, 0) << r.output;
    std::ifstream in(out / "summary.csv");
    std::string rows;
    for (std::string line; std::getline(in, line);)
      if (line.rfind(method + ",", 0) == 0) rows += line.substr(method.size()) + "\n";
    return rows;
  };
  const std::string wt = steady(paper + " --methods akf-auto-wt", "akf-auto-wt");
  const std::string plain = steady(paper + " --methods akf-auto", "akf-auto");
  ASSERT_FALSE(wt.empty());
  EXPECT_NE(wt, plain);
  EXPECT_EQ(steady(paper + " --methods akf-auto --within-trial inverse", "akf-auto"), wt);
  const fs::path on = fs::path(::testing::TempDir()) / "akf_cli_wt_on.yaml";
  std::ofstream(on) << replace(paper_text(), "  error_source: measured\n",
                               "  error_source: measured\n  within_trial: {mode: inverse}\n");
  EXPECT_EQ(steady(on.string() + " --methods akf-auto", "akf-auto"), wt);
  EXPECT_EQ(steady(on.string() + " --methods akf-auto --within-trial off", "akf-auto"), plain);
}

TEST(SimCli, WritesTheCsvFilesAndTheTable) {
  const fs::path out = fs::path(::testing::TempDir()) / "akf_cli_good";
  fs::remove_all(out);
  const std::string scenario = std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/paper.yaml";
  const Result r = run(scenario + " --out " + out.string() + " --trials 5 --methods pid,akf-auto");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("akf-auto"), std::string::npos);
  EXPECT_NE(r.output.find("trial   5/5"), std::string::npos) << "progress per trial";
  std::ifstream trials(out / "trials.csv");
  std::string header;
  std::getline(trials, header);
  EXPECT_EQ(header.rfind("trial,method,axis,mae,mae_true,rms,max_abs", 0), 0U) << header;
  int rows = 0;
  for (std::string line; std::getline(trials, line);) ++rows;
  EXPECT_EQ(rows, 2 * 5 * 2);
  std::ifstream traces(out / "traces.csv");
  rows = 0;
  for (std::string line; std::getline(traces, line);) ++rows;
  EXPECT_EQ(rows, 1 + 2 * 2 * 201);
  const Result sweep =
      run(scenario + " --out " + out.string() + " --trials 3 --sweep 10,1000 --quiet");
  ASSERT_EQ(sweep.status, 0) << sweep.output;
  EXPECT_TRUE(fs::exists(out / "sweep.csv"));
}
