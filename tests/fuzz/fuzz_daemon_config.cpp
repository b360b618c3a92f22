// libFuzzer target: the daemon's configuration loader and the scenario loader on arbitrary bytes.
//
// The bytes are written to c.yaml in a temporary directory of this process (fuzz_support.hpp)
// and loaded with load_daemon_config, then with load_scenario. ConfigError and ReferenceError
// are the loaders' answers to a bad file; any other exception is a finding (it would reach
// akf-ilcd's main as "anything else", exit 1, instead of naming the file, line and key), and so
// is every crash, leak, UB and timeout.
//
// The relative paths a file may name (bus.scenario, trial.reference) resolve against the
// temporary directory, where only c.yaml exists, so `reference: c.yaml` or `scenario: c.yaml`
// makes the loaders read the input as a CSV or scenario too (the dictionary has the name).
// Absolute paths are left alone, with one exception: an input naming anything that is neither a
// regular file of at most 1 MiB nor a directory (/dev/zero, /dev/stdin, a FIFO, a huge file) is
// skipped, since reading it would hang or exhaust memory in ways that say nothing about the
// loaders. Skipped too: trial.samples above 10^5. N may be up to 10^7, and everything the
// loaders and the learning hash do is O(N) there, but under ASan and coverage one such load
// takes several seconds, so the fuzzer would only measure the sanitizers (and report timeouts).
//
// Invariants of a file that loads: 1..8 axes with unique names and node ids 1..127, the
// reference has one column per axis and N = trial.samples, the simulated drives match the axes,
// and the learning hash is the same when the file is loaded again. Of a scenario that loads: at
// least one axis, the reference's columns and N match, the steady-state window lies in the run.
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "fuzz_support.hpp"
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/reference/reference.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace {

namespace fs = std::filesystem;

[[noreturn]] void violated(const std::string& what) {
  std::fprintf(stderr, "fuzz_daemon_config: %s\n", what.c_str());
  std::abort();
}

void check(bool ok, const char* what) {
  if (!ok) violated(std::string("invariant violated: ") + what);
}

const fs::path& work_dir() {
  return akfilc::fuzz::work_dir("akfilc-fuzz-config");
}

// trial.samples above this are not loaded (see the header).
constexpr long kMaxFuzzSamples = 100000;

bool large_n(const YAML::Node& root) {
  if (!root.IsMap()) return false;
  // (A missing key gives an invalid node, on which everything but IsDefined() throws.)
  const YAML::Node trial = root["trial"];
  if (!trial.IsDefined() || !trial.IsMap()) return false;
  const YAML::Node samples = trial["samples"];
  long n = 0;
  return samples.IsDefined() && samples.IsScalar() && YAML::convert<long>::decode(samples, n) &&
         n > kMaxFuzzSamples;
}

// False for an input not to load (see the header): a scalar of the document names something the
// loaders must not be sent to read, or N is large. Walks at most kMaxNodes nodes: aliases can
// make a small document a huge graph (or a cyclic one, `&a [*a]`), which the loaders never walk
// but a naive walk would.
bool worth_loading(const std::string& text) {
  // Without '/', a name stays in the temporary directory, and without "samples" there is no N;
  // a backslash can spell either in a double-quoted scalar ("\x2f"). Most inputs need no parse.
  if (text.find_first_of("/\\") == std::string::npos && text.find("samples") == std::string::npos) {
    return true;
  }
  constexpr std::size_t kMaxNodes = 20000;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception&) {
    return true;  // the loaders reject it before reading any path
  }
  if (large_n(root)) return false;
  std::vector<YAML::Node> todo{root};
  std::size_t seen = 0;
  while (!todo.empty()) {
    if (++seen > kMaxNodes) return false;
    const YAML::Node n = todo.back();
    todo.pop_back();
    if (n.IsScalar()) {
      const std::string& s = n.Scalar();
      // A name without '/' is in the temporary directory, where only c.yaml is.
      if (s.find('/') == std::string::npos || s.find('\0') != std::string::npos ||
          s.size() > 4096) {
        continue;
      }
      fs::path p(s);
      if (p.is_relative()) p = work_dir() / p;
      struct stat st {};
      if (::stat(p.c_str(), &st) != 0) continue;  // nothing there: the loaders say so
      if (S_ISDIR(st.st_mode)) continue;
      if (!S_ISREG(st.st_mode) || st.st_size > (1 << 20)) return false;
    } else if (n.IsSequence()) {
      for (const auto& e : n) todo.push_back(e);
    } else if (n.IsMap()) {
      for (const auto& kv : n) {
        todo.push_back(kv.first);
        todo.push_back(kv.second);
      }
    }
  }
  return true;
}

void check_daemon_config(const akfilc::daemon::DaemonConfig& c, const std::string& path) {
  using akfilc::daemon::BusBackend;
  check(!c.axes.empty() && c.axes.size() <= akfilc::drive::kMaxAxes, "axis count out of 1..8");
  std::set<std::string> names;
  std::set<unsigned> nodes;
  for (const auto& a : c.axes) {
    check(names.insert(a.name).second, "duplicate axis name loaded");
    check(nodes.insert(a.node).second, "duplicate node id loaded");
    check(a.node >= 1 && a.node <= 127, "node id out of 1..127");
    check(a.position_step > 0 && a.command_step > 0 && a.u_max > 0, "non-positive scale");
  }
  const akfilc::Reference& r = c.trial.reference;
  check(r.axes() == static_cast<int>(c.axes.size()), "reference columns != axes");
  check(r.samples() == c.trial.samples && c.trial.samples >= 1, "reference N != trial.samples");
  if (c.bus.backend == BusBackend::simulated) {
    check(c.bus.simulation.axes.size() == c.axes.size(), "simulated drives != axes");
  }
  check(akfilc::daemon::learning_hash(akfilc::daemon::load_daemon_config(path)) ==
            akfilc::daemon::learning_hash(c),
        "loading the same file twice gives another learning hash");
}

void check_scenario(const akfilc::Scenario& s) {
  check(!s.axes.empty(), "a scenario without axes loaded");
  check(s.reference.axes() == static_cast<int>(s.axes.size()), "scenario reference columns");
  check(s.reference.samples() == s.samples && s.samples >= 1, "scenario reference N");
  // (Empty for 1 or 2 trials: the summary then shows NaN, as MethodRun::steady_mae documents.)
  check(s.trials >= 1 && s.steady_from() >= 0 && s.steady_from() <= s.trials,
        "steady-state window outside the run");
}

template <typename Load, typename Check>
void run(const char* loader, Load load, Check check_result) {
  try {
    check_result(load());
  } catch (const akfilc::ConfigError& e) {
    check(std::strlen(e.what()) > 0 && !e.file().empty(), "ConfigError without file or text");
  } catch (const akfilc::ReferenceError& e) {
    check(std::strlen(e.what()) > 0, "ReferenceError without text");
  } catch (const std::exception& e) {
    violated(std::string(loader) +
             " threw something other than ConfigError/ReferenceError: " + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string path = (work_dir() / "c.yaml").string();
  akfilc::fuzz::write_file(path, data, size);
  if (!worth_loading(text)) return -1;  // not added to the corpus

  run(
      "load_daemon_config", [&] { return akfilc::daemon::load_daemon_config(path); },
      [&](const akfilc::daemon::DaemonConfig& c) { check_daemon_config(c, path); });
  run(
      "load_scenario", [&] { return akfilc::load_scenario(path); },
      [](const akfilc::Scenario& s) { check_scenario(s); });
  return 0;
}
