#pragma once
// The shop floor in miniature: akf-ilcd daemons with distinct machine ids on one DDS domain over
// loopback (tests/ops' configuration: N = 50 at 500 Hz, simulated drives), akf-ilc-exporter
// scraped over loopback HTTP, and the real Prometheus server (Debian's) on 127.0.0.1.

#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <sys/resource.h>

#include "../ops/ops_harness.hpp"
#include "http.hpp"

namespace akfilc::test {

inline const std::string kExporter = AKFILC_EXPORTER_PATH;
inline const std::string kPrometheus = AKFILC_PROMETHEUS_PATH;
inline std::string rules_file() {
  return source_path("share/prometheus/akf-ilc.rules.yml");
}

/// One machine's daemon configuration: tests/ops' (when_done: idle), machine id `machine`, no
/// traces (nothing here reads them), `trials` trials; `extra` replacements applied last.
inline std::string fleet_config(const std::string& dir, int domain, const std::string& machine,
                                int trials, Replacements extra = {}) {
  extra.insert(extra.begin(), {{"machine_id: gantry-sim", "machine_id: " + machine},
                               {"traces: true", "traces: false"}});
  return ops_config(dir, domain, trials, extra);
}

/// akf-ilc-exporter on a free port of 127.0.0.1 (--listen 127.0.0.1:0), domain `domain`.
class Exporter {
 public:
  Exporter(const std::string& dir, int domain)
      : p_(concat({kExporter, "--listen", "127.0.0.1:0"}, dds_args(domain)), dir + "/exporter.out",
           dir + "/exporter.err") {}

  /// The port it serves on, from its "serving http://127.0.0.1:PORT/metrics" line; -1 if it
  /// did not say so within `timeout_s`.
  int wait_port(double timeout_s) {
    static const std::regex re(R"(serving http://127\.0\.0\.1:([0-9]+)/metrics)");
    std::smatch m;
    wait_until(
        [&] {
          err_ = p_.err();
          return std::regex_search(err_, m, re);
        },
        timeout_s, 0.02);
    port_ = m.empty() ? -1 : std::stoi(m[1].str());
    return port_;
  }
  int port() const { return port_; }
  /// One scrape of /metrics as samples; empty if the scrape failed.
  std::map<std::string, double> scrape() const {
    const HttpReply r = http_get(port_, "/metrics");
    return r.status == 200 ? parse_metrics(r.body) : std::map<std::string, double>{};
  }
  /// The lines of one scrape that name `machine` (for failure messages).
  std::string lines_of(const std::string& machine) const {
    std::istringstream in(http_get(port_, "/metrics").body);
    std::string out;
    for (std::string l; std::getline(in, l);) {
      if (l.find("machine_id=\"" + machine + "\"") != std::string::npos) out += l + "\n";
    }
    return out;
  }
  Process& process() { return p_; }
  std::string log() const { return p_.err(); }

 private:
  Process p_;
  std::string err_;
  int port_ = -1;
};

/// CPU seconds (user + system) and resident memory [kB] of a process, from /proc.
struct ProcessCost {
  double cpu_s = 0.0;
  long rss_kb = 0;
};

inline ProcessCost process_cost(pid_t pid) {
  ProcessCost c;
  std::istringstream stat(slurp("/proc/" + std::to_string(pid) + "/stat"));
  std::string s = stat.str();
  const auto close = s.rfind(')');  // the command may hold spaces
  if (close == std::string::npos) return c;
  std::istringstream rest(s.substr(close + 2));
  std::string f;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> f; ++i) {
    if (i == 14) utime = std::stoull(f);
    if (i == 15) stime = std::stoull(f);
  }
  c.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  std::istringstream status(slurp("/proc/" + std::to_string(pid) + "/status"));
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) c.rss_kb = std::stol(line.substr(6));
  }
  return c;
}

}  // namespace akfilc::test
