#pragma once
// The DDS Security tests' side of the daemon: a test PKI from tools/make-dds-pki, and the real
// akf-ilcd on config/default.yaml shortened like tests/daemon_process (N = 50 at 500 Hz, trials
// until stopped) with its dds section pointed at a given Cyclone XML and domain.

#include <chrono>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "../daemon_process/process_harness.hpp"

namespace akfilc::test::security {

inline const std::string kDaemon = AKFILC_DAEMON_PATH;
inline const std::string kMakePki = source_path("tools/make-dds-pki");
inline const std::string kMachine = "gantry-sim";  // machine_id of config/default.yaml

using Clock = std::chrono::steady_clock;

inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

inline void sleep_ms(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

inline std::size_t trials_in(const std::string& log) {
  return trial_lines(log).size();
}

/// Runs a command to its end; its output in `log_file`. Returns the exit status.
inline ExitStatus run(std::vector<std::string> args, const std::string& log_file,
                      double timeout_s = 60.0) {
  Process p(std::move(args), log_file, "");
  if (!p.started()) return {};
  return p.wait(timeout_s);
}

/// `yaml` with the `dds:` section's enabled, domain_id and config set (the rest of each line, a
/// comment, goes). Line by line rather than by fixed text: the section's comments may change.
inline void set_dds(const std::string& yaml, int domain, const std::string& xml) {
  const std::vector<std::pair<std::string, std::string>> keys{
      {"  enabled:", "  enabled: true"},
      {"  domain_id:", "  domain_id: " + std::to_string(domain)},
      {"  config:", "  config: " + xml}};
  std::vector<int> found(keys.size(), 0);
  std::istringstream in(slurp(yaml));
  std::ostringstream out;
  bool in_dds = false;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != ' ' && line[0] != '#') in_dds = line.rfind("dds:", 0) == 0;
    for (std::size_t k = 0; in_dds && k < keys.size(); ++k) {
      if (line.rfind(keys[k].first, 0) == 0) {
        line = keys[k].second;
        ++found[k];
      }
    }
    out << line << '\n';
  }
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (found[k] != 1)
      throw std::runtime_error("dds." + keys[k].first.substr(2) + " found " +
                               std::to_string(found[k]) + " times in " + yaml);
  }
  write_text(yaml, out.str());
}

/// The daemon on a shortened config/default.yaml (N = 50 at 500 Hz, trials until stopped) with
/// `dds.domain_id` = `domain` and `dds.config` = `xml`.
class Daemon {
 public:
  Daemon(const std::string& dir, int domain, const std::string& xml) {
    const std::string yaml = fast_default_config(dir, dir + "/state", 0);
    set_dds(yaml, domain, xml);
    proc_ = std::make_unique<Process>(std::vector<std::string>{kDaemon, yaml},
                                      dir + "/akf-ilcd.out", dir + "/akf-ilcd.err");
  }
  Process& proc() { return *proc_; }
  std::string log() const { return proc_->err(); }
  /// Until the first trial is reported (the DDS participant exists before the drives start).
  bool wait_running() {
    return wait_until([&] { return trials_in(log()) >= 1 || !proc_->running(); }, 60.0) &&
           proc_->running();
  }

 private:
  std::unique_ptr<Process> proc_;
};

/// A test PKI for `domain` in `dir`/pki; fails the test if tools/make-dds-pki fails.
inline std::string make_pki(const std::string& dir, int domain) {
  const std::string pki = dir + "/pki";
  const auto st = run({kMakePki, pki, "--domain", std::to_string(domain), "--machine", kMachine},
                      dir + "/make-dds-pki.log");
  EXPECT_TRUE(st.exited && st.code == 0) << "tools/make-dds-pki: " << describe(st) << "\n"
                                         << slurp(dir + "/make-dds-pki.log");
  return pki;
}

}  // namespace akfilc::test::security
