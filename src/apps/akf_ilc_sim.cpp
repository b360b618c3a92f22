// akf-ilc-sim: the offline experiment of the paper (spec section 8).
//
//   akf-ilc-sim SCENARIO.yaml --out DIR [--methods pid,norm-ilc,akf-hold,akf-trend,akf-auto]
//               [--trials N] [--seed S] [--sweep q1,q2,...] [--quiet]
//
// Exit status: 0 done, 2 bad command line or scenario (nothing is written), 1 other failures.

#include <cstdio>
#include <exception>
#include <filesystem>
#include <getopt.h>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/experiment/report.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/experiment/scenario.hpp>

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-sim SCENARIO.yaml --out DIR [--methods LIST] [--trials N] [--seed S]\n"
    "                   [--sweep Q1,Q2,...] [--quiet]\n"
    "  --methods  comma-separated: pid, norm-ilc, akf-hold, akf-trend, akf-auto, oracle\n"
    "             (default: the first five; with --sweep: akf-auto)\n"
    "  --trials   number of trials (default: the scenario's, 50 in the shipped ones)\n"
    "  --seed     seed of the noise streams (default: the scenario's)\n"
    "  --sweep    run once per value of the tracking weight q (the paper's Fig. 3)\n"
    "  --quiet    no per-trial progress\n";

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

[[noreturn]] void usage_error(const std::string& what) {
  akfilc::apps::usage_exit("akf-ilc-sim", what, kUsage);
}

long parse_long(const char* s, const char* what, long lo, long hi) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s, &end, 10);
  if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
    usage_error(std::string(what) + ": expected a whole number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + s + "'");
  }
  return v;
}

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

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir;
  std::string methods_arg;
  std::string sweep_arg;
  long trials = -1;
  long seed = -1;
  bool quiet = false;
  static const option options[] = {
      {"out", required_argument, nullptr, 'o'},    {"methods", required_argument, nullptr, 'm'},
      {"trials", required_argument, nullptr, 't'}, {"seed", required_argument, nullptr, 's'},
      {"sweep", required_argument, nullptr, 'w'},  {"quiet", no_argument, nullptr, 'q'},
      {"help", no_argument, nullptr, 'h'},         {nullptr, 0, nullptr, 0}};
  opterr = 0;
  int c = 0;
  while ((c = getopt_long(argc, argv, "o:m:t:s:w:qh", options, nullptr)) != -1) {
    switch (c) {
      case 'o':
        out_dir = optarg;
        break;
      case 'm':
        methods_arg = optarg;
        break;
      case 't':
        trials = parse_long(optarg, "--trials", 1, 100000);
        break;
      case 's':
        seed = parse_long(optarg, "--seed", 0, 0x7fffffffffffffffL);
        break;
      case 'w':
        sweep_arg = optarg;
        break;
      case 'q':
        quiet = true;
        break;
      case 'h':
        std::cout << kUsage;
        return 0;
      default:
        usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    }
  }
  if (optind != argc - 1) usage_error("expected exactly one scenario file");
  if (out_dir.empty()) usage_error("--out DIR is required");
  const std::string scenario_path = argv[optind];

  akfilc::Scenario scenario;
  std::vector<akfilc::Method> methods;
  std::vector<double> sweep;
  try {
    scenario = akfilc::load_scenario(scenario_path);
    if (trials > 0) scenario.trials = static_cast<int>(trials);
    if (seed >= 0) scenario.seed = static_cast<std::uint64_t>(seed);
    if (trials > 0) {
      // Re-check what depends on the number of trials (wear must not reach zero gain).
      for (const auto& a : scenario.axes) {
        if (1.0 - a.plant.variation.wear * (scenario.trials - 1) <= 0.0) {
          usage_error("--trials " + std::to_string(trials) + ": the wear of axis " + a.plant.name +
                      " would drive its gain to zero");
        }
      }
    }
    for (const auto& m : split(methods_arg)) methods.push_back(akfilc::parse_method(m));
    for (const auto& q : split(sweep_arg)) {
      char* end = nullptr;
      const double v = std::strtod(q.c_str(), &end);
      if (end == q.c_str() || *end != '\0' || !(v > 0.0) || !std::isfinite(v)) {
        usage_error("--sweep: '" + q + "' is not a positive number");
      }
      sweep.push_back(v);
    }
  } catch (const akfilc::ConfigError& e) {
    std::cerr << "akf-ilc-sim: " << e.what() << "\n";
    return 2;
  } catch (const akfilc::ReferenceError& e) {
    std::cerr << "akf-ilc-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    usage_error(e.what());
  }
  if (methods.empty()) {
    methods = sweep.empty() ? akfilc::default_methods()
                            : std::vector<akfilc::Method>{akfilc::Method::akf_auto};
  }

  try {
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path dir(out_dir);
    if (!sweep.empty()) {
      bool header = true;
      for (double q : sweep) {
        akfilc::Scenario sq = scenario;
        sq.weights.q = q;
        std::ostringstream label;
        label << "q=" << q << " ";
        const auto runs = run_all(sq, methods, quiet, label.str());
        akfilc::append_sweep_csv((dir / "sweep.csv").string(), sq, q, runs, header);
        header = false;
        std::cout << akfilc::summary_table(sq, runs) << "\n";
      }
      std::cout << "wrote " << (dir / "sweep.csv").string() << "\n";
      return 0;
    }
    const auto runs = run_all(scenario, methods, quiet, "");
    akfilc::write_trials_csv((dir / "trials.csv").string(), scenario, runs);
    akfilc::write_traces_csv((dir / "traces.csv").string(), scenario, runs);
    akfilc::write_summary_csv((dir / "summary.csv").string(), scenario, runs);
    std::cout << akfilc::summary_table(scenario, runs);
    std::cout << "wrote " << (dir / "trials.csv").string() << ", traces.csv, summary.csv\n";
    for (const auto& r : runs) {
      if (r.diverged) return 3;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-sim: " << e.what() << "\n";
    return 1;
  }
}
