#pragma once
// Runs the real akf-ilcd (and akf-ilc-drive-sim, candump) as separate processes: configuration
// files derived from the shipped ones by text replacement, the child's stdout and stderr in
// files, its log parsed for trial lines, waits with timeouts.

#include <algorithm>
#include <chrono>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <signal.h>
#include <spawn.h>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace akfilc::test {

namespace fs = std::filesystem;

inline std::string source_path(const std::string& rel) {
  return std::string(AKFILC_SOURCE_DIR) + "/" + rel;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

/// A fresh, empty directory under the test's temporary directory.
inline std::string fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("akfilcd_proc_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

/// `text` with the single occurrence of `from` replaced by `to`; throws if `from` occurs zero
/// or several times (a shipped file that changed must fail the test, not silently run another
/// configuration).
inline std::string replace_unique(std::string text, const std::string& from,
                                  const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not in the config text");
  if (text.find(from, at + 1) != std::string::npos)
    throw std::runtime_error("'" + from + "' occurs more than once in the config text");
  return text.replace(at, from.size(), to);
}

/// `text` with every occurrence of `from` replaced by `to`; throws if there is none.
inline std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not in the config text");
  for (; at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

using Replacements = std::vector<std::pair<std::string, std::string>>;

/// Writes `<dir>/<name>` = the shipped config `shipped` (relative to the repository) with the
/// replacements applied; returns its path.
inline std::string derived_config(const std::string& dir, const std::string& name,
                                  const std::string& shipped, const Replacements& changes) {
  std::string text = slurp(source_path(shipped));
  if (text.empty()) throw std::runtime_error("cannot read " + shipped);
  for (const auto& [from, to] : changes) text = replace_unique(std::move(text), from, to);
  // The shipped EDS files are named relative to the shipped configuration (where it names one).
  if (text.find("eds: eds/") != std::string::npos)
    text = replace_all(std::move(text), "eds: eds/", "eds: " + source_path("config/eds") + "/");
  const std::string path = (fs::path(dir) / name).string();
  write_text(path, text);
  return path;
}

/// config/default.yaml for short runs: N = 50 of the paper profile at 500 Hz (the plant is
/// SYNC-driven, so the period changes only the wall time), state in `state_dir`. The paper's
/// profile in 50 samples steps up to 0.025 m per sample: max_step (a safety limit, not in the
/// learning hash) goes from 0.01 to 0.05 on both axes, or the loader refuses the reference; and
/// the (disabled) EMCY injection's sample 100 becomes 10, or the loader refuses it as beyond N.
/// DDS is off unless `dds_domain` >= 0 (then on that domain, loopback only): tests that run in
/// parallel must not share a domain.
inline std::string fast_default_config(const std::string& dir, const std::string& state_dir,
                                       int trials, Replacements extra = {}, int dds_domain = -1) {
  std::string text =
      replace_all(slurp(source_path("config/default.yaml")), "max_step: 0.01 ", "max_step: 0.05 ");
  Replacements r{{"state_dir: out/state", "state_dir: " + state_dir},
                 {"samples: 200", "samples: 50"},
                 {"period: 0.01 ", "period: 0.002 "},
                 {"trials: 50", "trials: " + std::to_string(trials)},
                 {"lock_memory: true", "lock_memory: false"},
                 {"emcy: {trial: -1, sample: 100,", "emcy: {trial: -1, sample: 10,"},
                 {"config: dds/loopback.xml", "config: " + source_path("config/dds/loopback.xml")},
                 {"domain_id: 0 ", "domain_id: " + std::to_string(std::max(dds_domain, 0)) + " "}};
  if (dds_domain < 0)
    r.push_back({"enabled: true                    # false: no DDS", "enabled: false # no DDS"});
  r.insert(r.end(), extra.begin(), extra.end());
  for (const auto& [from, to] : r) text = replace_unique(std::move(text), from, to);
  const std::string path = (fs::path(dir) / "akf-ilcd.yaml").string();
  write_text(path, text);
  return path;
}

struct ExitStatus {
  bool exited = false;  ///< false: killed by a signal (or still running after the timeout)
  int code = -1;        ///< exit code, or the signal number when !exited
  bool timed_out = false;
};

inline std::string describe(const ExitStatus& s) {
  if (s.timed_out) return "still running after the timeout";
  return s.exited ? "exit " + std::to_string(s.code) : "signal " + std::to_string(s.code);
}

/// A child process; its stdout and stderr go to files. The destructor kills it (SIGKILL) if it
/// is still running, so that a failing test leaves nothing behind.
class Process {
 public:
  Process(std::vector<std::string> args, const std::string& stdout_file,
          const std::string& stderr_file)
      : stdout_file_(stdout_file), stderr_file_(stderr_file) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    if (stderr_file.empty()) {
      posix_spawn_file_actions_adddup2(&fa, 1, 2);
    } else {
      posix_spawn_file_actions_addopen(&fa, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      waitpid(pid_, &st, 0);
    }
  }
  bool started() const { return pid_ > 0 || reaped_; }
  pid_t pid() const { return pid_; }
  void signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  /// Waits up to `timeout_s` for the child to end.
  ExitStatus wait(double timeout_s) {
    if (reaped_) return status_;
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      int st = 0;
      const pid_t r = waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        pid_ = -1;
        status_.exited = WIFEXITED(st);
        status_.code = WIFEXITED(st) ? WEXITSTATUS(st) : WTERMSIG(st);
        return status_;
      }
      if (r < 0 ||
          std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)) {
        ExitStatus s;
        s.timed_out = true;
        return s;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  bool running() {
    if (reaped_ || pid_ <= 0) return false;
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      pid_ = -1;
      status_.exited = WIFEXITED(st);
      status_.code = WIFEXITED(st) ? WEXITSTATUS(st) : WTERMSIG(st);
      return false;
    }
    return true;
  }
  /// kill -9 and reap.
  ExitStatus kill9() {
    signal(SIGKILL);
    return wait(10.0);
  }
  std::string out() const { return slurp(stdout_file_); }
  std::string err() const { return stderr_file_.empty() ? out() : slurp(stderr_file_); }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  ExitStatus status_;
  std::string stdout_file_, stderr_file_;
};

/// One `trial N  X a  Y b ...` line of the daemon's log.
struct TrialLine {
  long trial = -1;
  std::vector<double> mae;
  bool learned = true;
};

inline std::vector<TrialLine> trial_lines(const std::string& log) {
  // A trial that was not learned from may report nan.
  static const std::regex re(
      R"(: trial +([0-9]+)((?:  [A-Za-z0-9_.-]+ [-+.0-9eEnaif]+)+)  overruns)");
  static const std::regex axis(R"(  [A-Za-z0-9_.-]+ ([-+.0-9eEnaif]+))");
  std::vector<TrialLine> out;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    TrialLine t;
    t.trial = std::stol(m[1].str());
    const std::string maes = m[2].str();
    for (std::sregex_iterator it(maes.begin(), maes.end(), axis), end; it != end; ++it)
      t.mae.push_back(std::stod((*it)[1].str()));
    t.learned = line.find("(not learned)") == std::string::npos;
    out.push_back(t);
  }
  return out;
}

/// The trial N of `resuming from FILE at trial N`, if the log has it.
inline std::optional<long> resumed_at(const std::string& log) {
  static const std::regex re(R"(resuming from (\S+) at trial ([0-9]+))");
  std::smatch m;
  if (!std::regex_search(log, m, re)) return std::nullopt;
  return std::stol(m[2].str());
}

/// Polls until `pred()` or the timeout; returns pred().
template <typename Pred>
bool wait_until(Pred pred, double timeout_s, double poll_s = 0.005) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!pred()) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s))
      return pred();
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
  }
  return true;
}

/// The files of `dir` whose name contains `part`.
inline std::vector<std::string> files_containing(const std::string& dir, const std::string& part) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.find(part) != std::string::npos) out.push_back(e.path().string());
  }
  return out;
}

}  // namespace akfilc::test
