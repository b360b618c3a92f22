#pragma once
// The operator tools against the real daemon: akf-ilcd on config/default.yaml shortened as in
// tests/daemon_process (N = 50 at 500 Hz, in-process simulated drives) on a DDS domain of the
// test's own over loopback only, akf-ilc-monitor and akf-ilc-ctl as separate processes.

#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../daemon_process/process_harness.hpp"

namespace akfilc::test {

/// Sets a command's kind to the 32-bit value `raw`, which may lie beyond the IDL enum's values:
/// storing that through the C enum type would be undefined behaviour in C++ (UBSan: "load of
/// value 42, which is not a valid value for type akfilc_dds_CommandKind").
template <typename Command>
void set_raw_kind(Command& c, std::int32_t raw) {
  static_assert(sizeof(c.kind) == sizeof(raw), "the IDL enum is a 32-bit int on the wire");
  std::memcpy(&c.kind, &raw, sizeof raw);
}

inline const std::string kDaemon = AKFILC_DAEMON_PATH;
inline const std::string kMonitor = AKFILC_MONITOR_PATH;
inline const std::string kCtl = AKFILC_CTL_PATH;
/// Loopback only, unicast discovery: nothing a test does leaves lo.
inline std::string loopback_xml() {
  return source_path("config/dds/loopback.xml");
}

/// The daemon's configuration for domain `domain`: config/default.yaml shortened as
/// tests/daemon_process's fast_default_config does it (N = 50 at 500 Hz, the paper's profile with
/// max_step 0.05, the EMCY injection's sample inside N, no mlockall), `trials` (0: until
/// stopped), when_done: idle (the daemon stays up for commands), the loopback XML by absolute
/// path (the YAML lives in a temporary directory); `extra` replacements applied last. Derived
/// here rather than through fast_default_config, whose DDS defaults are the daemon tests' own.
inline std::string ops_config(const std::string& dir, int domain, int trials,
                              Replacements extra = {}) {
  std::string text =
      replace_all(slurp(source_path("config/default.yaml")), "max_step: 0.01 ", "max_step: 0.05 ");
  Replacements r{{"state_dir: out/state", "state_dir: " + dir + "/state"},
                 {"samples: 200", "samples: 50"},
                 {"period: 0.01 ", "period: 0.002 "},
                 {"trials: 50", "trials: " + std::to_string(trials)},
                 {"lock_memory: true", "lock_memory: false"},
                 {"emcy: {trial: -1, sample: 100,", "emcy: {trial: -1, sample: 10,"},
                 {"domain_id: 0 ", "domain_id: " + std::to_string(domain) + " "},
                 {"config: dds/loopback.xml", "config: " + loopback_xml()},
                 {"when_done: exit", "when_done: idle"}};
  r.insert(r.end(), extra.begin(), extra.end());
  for (const auto& [from, to] : r) text = replace_unique(std::move(text), from, to);
  const std::string path = (fs::path(dir) / "akf-ilcd.yaml").string();
  write_text(path, text);
  return path;
}

/// --domain N --dds-config XML, for either tool.
inline std::vector<std::string> dds_args(int domain) {
  return {"--domain", std::to_string(domain), "--dds-config", loopback_xml()};
}

inline std::vector<std::string> concat(std::vector<std::string> a,
                                       const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

struct ToolRun {
  ExitStatus status;
  std::string out, err;
  double seconds = 0.0;
};

/// Runs a tool to its end (killed after `timeout_s`).
inline ToolRun run_tool(const std::vector<std::string>& args, const std::string& dir,
                        const std::string& name, double timeout_s = 30.0) {
  const auto t0 = std::chrono::steady_clock::now();
  Process p(args, dir + "/" + name + ".out", dir + "/" + name + ".err");
  ToolRun r;
  r.status = p.wait(timeout_s);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.status.timed_out) p.kill9();
  r.out = p.out();
  r.err = p.err();
  return r;
}

inline std::string describe(const ToolRun& r) {
  return describe(r.status) + " after " + std::to_string(r.seconds) + " s\nstdout:\n" + r.out +
         "stderr:\n" + r.err;
}

inline bool exited_with(const ToolRun& r, int code) {
  return r.status.exited && r.status.code == code;
}

/// The JSON objects of `text`, one a line; a last line cut short (the writer was killed while
/// writing) is left out, any other line that does not parse throws.
inline std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      out.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::parse_error&) {
      if (in.peek() != std::char_traits<char>::eof() || text.back() == '\n') throw;
    }
  }
  return out;
}

inline std::vector<nlohmann::json> of_topic(const std::vector<nlohmann::json>& lines,
                                            const std::string& topic) {
  std::vector<nlohmann::json> out;
  for (const auto& j : lines) {
    if (j.value("topic", "") == topic) out.push_back(j);
  }
  return out;
}

inline std::int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

/// The number of occurrences of `what` in `text`.
inline std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

inline long last_trial(const std::string& log) {
  const auto lines = trial_lines(log);
  return lines.empty() ? -1 : lines.back().trial;
}

/// One row of the daemon's trials.csv (--out DIR).
struct CsvTrial {
  long trial = -1;
  std::string axis;
  double mae = 0.0;
  bool learned = true;
};

inline std::vector<CsvTrial> trials_csv(const std::string& path) {
  std::vector<CsvTrial> out;
  std::istringstream in(slurp(path));
  std::string line;
  std::getline(in, line);  // header: trial,method,axis,mae,...
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (f.size() < 5) continue;
    out.push_back({std::stol(f[0]), f[2], std::stod(f[3]), f[4] == "1"});
  }
  return out;
}

}  // namespace akfilc::test
