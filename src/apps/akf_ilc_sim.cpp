// akf-ilc-sim: the offline experiment of the paper (spec section 8).
//
//   akf-ilc-sim SCENARIO.yaml --out DIR [--methods pid,norm-ilc,akf-hold,akf-trend,akf-auto]
//               [--trials N] [--seed S] [--sweep q1,q2,...] [--within-trial MODE] [--quiet]
//
// Exit status: 0 done, 2 bad command line or scenario (nothing is written), 1 other failures.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "config_exit.hpp"
#include <akfilc/experiment/report.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-sim SCENARIO.yaml --out DIR [--methods LIST] [--trials N] [--seed S]\n"
    "                   [--sweep Q1,Q2,...] [--within-trial off|inverse] [--quiet]\n"
    "  --out DIR  where the CSV files go (required)\n"
    "  --methods  comma-separated: pid, norm-ilc, akf-hold, akf-trend, akf-auto, akf-auto-wt,\n"
    "             oracle, oracle-causal\n"
    "             (default: the first five; with --sweep: akf-auto)\n"
    "  --trials   number of trials (default: the scenario's, 50 in the shipped ones)\n"
    "  --seed     seed of the noise streams (default: the scenario's)\n"
    "  --sweep    run once per value of the tracking weight q (the paper's Fig. 3)\n"
    "  --within-trial  the within-trial correction of akf-hold, akf-trend and akf-auto on every\n"
    "             axis, whatever the scenario says (akf-auto-wt: always inverse)\n"
    "  --quiet    no per-trial progress\n"
    "  --help     this text\n"
    "  --version  the version and the git revision it was built from\n"
    "Runs the offline experiment of SCENARIO.yaml (config/scenarios/): every method on the same\n"
    "simulated plants and noise, writing the per-trial MAE and the traces as CSV to DIR.\n"
    "Exit status: 0 done; 2 bad command line or scenario; 1 anything else.\n";

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

const akfilc::apps::Cli kCli("akf-ilc-sim", kUsage);

// Runs the methods, two at a time (one per core), printing progress as trials finish.
std::vector<akfilc::MethodRun> run_all(const akfilc::Scenario& s,
                                       const std::vector<akfilc::Method>& methods, bool quiet,
                                       const std::string& label) {
  std::vector<akfilc::MethodRun> runs(methods.size());
  std::mutex print;
  auto progress = [&](const akfilc::MethodRun& run, int trial) {
    if (quiet) return;
    std::lock_guard<std::mutex> lock(print);
    std::fprintf(stderr, "%s%-10s trial %3d/%d", label.c_str(),
                 akfilc::to_string(run.method).c_str(), trial + 1, s.trials);
    for (std::size_t j = 0; j < s.axes.size(); ++j) {
      std::fprintf(stderr, "  %s mae %.3e", s.axes[j].plant.name.c_str(), run.trials.back()[j].mae);
    }
    if (run.diverged) std::fprintf(stderr, "  DIVERGED: %s", run.diverged_reason.c_str());
    std::fprintf(stderr, "\n");
  };
  const unsigned workers = std::max(1U, std::min(2U, std::thread::hardware_concurrency()));
  std::vector<std::exception_ptr> errors(methods.size());
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < workers; ++w) {
    pool.emplace_back([&] {
      for (std::size_t m = next++; m < methods.size(); m = next++) {
        try {
          runs[m] = akfilc::run_method(s, methods[m], progress);
        } catch (...) {
          errors[m] = std::current_exception();
        }
      }
    });
  }
  for (auto& t : pool) t.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return runs;
}

struct SimOptions {
  std::string scenario_path;
  std::string out_dir;
  std::string methods_arg;
  std::string sweep_arg;
  std::string within_trial_arg;
  long trials = -1;
  long seed = -1;
  bool quiet = false;
};

SimOptions parse_cli(int argc, char** argv) {
  SimOptions o;
  const auto on_option = [&](int c, const char* arg) {
    switch (c) {
      case 'o':
        o.out_dir = arg;
        break;
      case 'm':
        o.methods_arg = arg;
        break;
      case 't':
        o.trials = kCli.whole(arg, "--trials", 1, 100000);
        break;
      case 's':
        o.seed = kCli.whole(arg, "--seed", 0, 0x7fffffffffffffffL);
        break;
      case 'w':
        o.sweep_arg = arg;
        break;
      case 'c':
        o.within_trial_arg = arg;
        break;
      case 'q':
        o.quiet = true;
        break;
    }
  };
  const int first = kCli.options(argc, argv,
                                 {{"out", 'o'},
                                  {"methods", 'm'},
                                  {"trials", 't'},
                                  {"seed", 's'},
                                  {"sweep", 'w'},
                                  {"within-trial", 'c'},
                                  {"quiet", 'q', no_argument}},
                                 on_option, "o:m:t:s:w:c:qh");
  if (first != argc - 1) kCli.usage_error("expected exactly one scenario file");
  if (o.out_dir.empty()) kCli.usage_error("--out DIR is required");
  o.scenario_path = argv[first];
  return o;
}

/// What a run needs: the scenario with the command line's overrides, the methods, the sweep.
struct Plan {
  akfilc::Scenario scenario;
  std::vector<akfilc::Method> methods;
  std::vector<double> sweep;
};

Plan build_plan(const SimOptions& o) {
  Plan p;
  p.scenario = akfilc::load_scenario(o.scenario_path);
  if (o.trials > 0) p.scenario.trials = static_cast<int>(o.trials);
  if (o.seed >= 0) p.scenario.seed = static_cast<std::uint64_t>(o.seed);
  if (o.trials > 0) {
    // Re-check what depends on the number of trials (wear must not reach zero gain).
    for (const auto& a : p.scenario.axes) {
      if (1.0 - a.plant.variation.wear * (p.scenario.trials - 1) <= 0.0) {
        kCli.usage_error("--trials " + std::to_string(o.trials) + ": the wear of axis " +
                         a.plant.name + " would drive its gain to zero");
      }
    }
  }
  if (!o.within_trial_arg.empty()) {
    const akfilc::WithinTrialMode mode = akfilc::parse_within_trial_mode(o.within_trial_arg);
    p.scenario.within_trial.mode = mode;
    for (auto& a : p.scenario.axes) a.within_trial.mode = mode;
  }
  for (const auto& m : split(o.methods_arg)) p.methods.push_back(akfilc::parse_method(m));
  for (const auto& q : split(o.sweep_arg)) {
    double v = 0.0;
    if (!akfilc::apps::parse_number(q.c_str(), v) || !(v > 0.0) || !std::isfinite(v))
      kCli.usage_error("--sweep: '" + q + "' is not a positive number");
    p.sweep.push_back(v);
  }
  if (!p.sweep.empty() && p.scenario.weights.bandwidth_hz > 0.0) {
    kCli.usage_error("--sweep varies q against a fixed rho, but " + o.scenario_path +
                     " sets learning.bandwidth_hz, which keeps rho / q and so the law the same");
  }
  if (p.methods.empty()) {
    p.methods = p.sweep.empty() ? akfilc::default_methods()
                                : std::vector<akfilc::Method>{akfilc::Method::akf_auto};
  }
  return p;
}

/// build_plan, or exit: 2 for a refused scenario, a usage error for an unknown method.
Plan make_plan(const SimOptions& o) {
  return akfilc::apps::load_or_exit("akf-ilc-sim", [&] {
    try {
      return build_plan(o);
    } catch (const std::invalid_argument& e) {
      kCli.usage_error(e.what());
    }
  });
}

/// --sweep: one run per q, all into sweep.csv.
int run_sweep(const Plan& p, const std::filesystem::path& dir, bool quiet) {
  bool header = true;
  for (double q : p.sweep) {
    akfilc::Scenario sq = p.scenario;
    sq.weights.q = q;
    std::ostringstream label;
    label << "q=" << q << " ";
    const auto runs = run_all(sq, p.methods, quiet, label.str());
    akfilc::append_sweep_csv((dir / "sweep.csv").string(), sq, q, runs, header);
    header = false;
    std::cout << akfilc::summary_table(sq, runs) << "\n";
  }
  std::cout << "wrote " << (dir / "sweep.csv").string() << "\n";
  return 0;
}

/// One run of every method; 3 if one diverged.
int run_once(const Plan& p, const std::filesystem::path& dir, bool quiet) {
  const auto runs = run_all(p.scenario, p.methods, quiet, "");
  akfilc::write_trials_csv((dir / "trials.csv").string(), p.scenario, runs);
  akfilc::write_traces_csv((dir / "traces.csv").string(), p.scenario, runs);
  akfilc::write_summary_csv((dir / "summary.csv").string(), p.scenario, runs);
  akfilc::write_parameters_csv((dir / "parameters.csv").string(), p.scenario, runs);
  std::cout << akfilc::summary_table(p.scenario, runs);
  std::cout << "wrote " << (dir / "trials.csv").string()
            << ", traces.csv, summary.csv, parameters.csv\n";
  for (const auto& r : runs) {
    if (r.diverged) return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const SimOptions opts = parse_cli(argc, argv);
  const Plan plan = make_plan(opts);
  try {
    std::filesystem::create_directories(opts.out_dir);
    const std::filesystem::path dir(opts.out_dir);
    return plan.sweep.empty() ? run_once(plan, dir, opts.quiet) : run_sweep(plan, dir, opts.quiet);
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-sim: " << e.what() << "\n";
    return 1;
  }
}
