// The daemon's configuration file (docs/configuration.md describes every key), read section by
// section (config_*.cpp).
//
// Reading order matters for the error messages and the defaults: the bus section comes first
// because, with the simulated backend, the scenario supplies each axis's plant, its homed
// position and its default nominal model; the learning section before the axes (an axis's
// within_trial block overrides the learning section's); the axes next, then the trial and its
// reference (whose column count and start values are checked against the axes), then the rest.
// Unknown keys are reported by each map's finish(), so a misspelt key never falls back to a
// default.

#include <bit>
#include <cstdio>
#include <filesystem>

#include "config_sections.hpp"

namespace akfilc::daemon {

namespace detail {

bool is_name(const std::string& s, std::size_t max_length) {
  if (s.empty() || s.size() > max_length) return false;
  for (const char c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void Canonical::number(const std::string& key, double v) {
  if (v == 0.0) v = 0.0;  // -0 and +0 behave identically: one learned state
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx",
                static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
  field(key, buf);
}

}  // namespace detail

namespace {

using namespace detail;

void read_machine_id(YamlMap& root, DaemonConfig& c) {
  c.machine_id = root.string("machine_id", c.machine_id);
  if (!is_name(c.machine_id, 64)) {
    root.fail("machine_id",
              "expected 1..64 characters of A-Z a-z 0-9 _ - . (it names the "
              "machine in logs and status topics), got '" +
                  c.machine_id + "'");
  }
}

void read_realtime(YamlMap& root, RealtimeConfig& rt) {
  if (auto m = root.map("realtime")) {
    rt.priority = static_cast<int>(m->integer("priority", rt.priority, 1, 99));
    // CPU_SETSIZE is 1024; whether the CPU exists is checked where the thread is pinned, since
    // a file may be validated on another machine than the one it runs on.
    rt.cpu = static_cast<int>(m->integer("cpu", rt.cpu, -1, 1023));
    rt.lock_memory = m->boolean("lock_memory", rt.lock_memory);
    m->finish();
  }
}

void read_state_dir(YamlMap& root, DaemonConfig& c) {
  c.state_dir = root.string("state_dir", c.state_dir);
  if (c.state_dir.empty()) root.fail("state_dir", "expected a directory, got an empty string");
}

void read_logging(YamlMap& root, LoggingConfig& log) {
  if (auto m = root.map("logging")) {
    log.level = m->choice("level", log.level, {"trace", "debug", "info", "warn", "error"});
    m->finish();
  }
}

void read_dds(YamlMap& root, DdsConfig& d) {
  auto m = root.map("dds");
  if (!m) return;
  d.enabled = m->boolean("enabled", true);
  // Cyclone's limit for a domain id is 232 (the port mapping of DDSI 2.x); 0xFFFFFFFF means
  // "the default" to Cyclone and is not a choice for a file.
  d.domain_id = static_cast<int>(m->integer("domain_id", d.domain_id, 0, 232));
  d.config_file = m->string("config", d.config_file);
  // Off: no participant is created, so the file is not needed (a host without DDS files).
  if (d.enabled && !d.config_file.empty()) {
    std::filesystem::path xml = d.config_file;
    if (xml.is_relative()) xml = std::filesystem::path(m->directory()) / xml;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(xml, ec))
      m->fail("config", "cannot read the Cyclone DDS configuration " + xml.string());
    d.config_file = xml.lexically_normal().string();
  }
  d.traces = m->boolean("traces", d.traces);
  d.stats_period = m->number("stats_period", d.stats_period, Range::closed(0.05, 3600));
  m->finish();
}

// Waiting in Fault is only useful if an operator can reset it: over DDS (akf-ilc-ctl).
void check_on_fault(Reading& r, const DaemonConfig& c) {
  if (c.trial.on_fault == TrialConfig::OnFault::wait && !c.dds.enabled && r.trial) {
    r.trial->fail("on_fault",
                  "wait needs dds.enabled: true (reset-fault comes from akf-ilc-ctl over DDS); "
                  "use exit");
  }
}

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace

DaemonConfig load_daemon_config(const std::string& path) {
  YamlMap root = YamlMap::load_file(path);
  // An example's site-specific values first, all at once: nothing else matters until then.
  root.refuse_placeholders(kPlaceholder);
  Reading r{root};
  DaemonConfig c;
  c.file = path;
  read_machine_id(root, c);
  read_bus(r, c);
  read_learning(r, c);
  read_axes(r, c);
  read_trial(r, c);
  if (r.learning) {
    check_bandwidth(*r.learning, c.learning.weights, c.trial.period);
    for (const auto& a : c.axes)
      check_bandwidth_rho(*r.learning, c.learning.weights, c.trial.period, a.nominal, a.name);
  }
  read_realtime(root, c.realtime);
  read_state_dir(root, c);
  read_logging(root, c.logging);
  read_dds(root, c.dds);
  check_on_fault(r, c);
  build_simulation(r, c);
  check_eds(r, c);
  root.finish();
  return c;
}

// What counts is what each section's table marks as hashed (config_axes.cpp, config_trial.cpp,
// config_learning.cpp); the rest can change between runs without invalidating the state.
std::uint64_t learning_hash(const DaemonConfig& config) {
  Canonical s;
  // Bump the version when the serialisation changes, so that an old state file is refused
  // rather than matched by accident.
  s.text("format", "akf-ilc learning hash 1");
  hash_axes(s, config.axes);
  hash_trial(s, config.trial);
  hash_learning(s, config.learning);
  return fnv1a64(s.str());
}

}  // namespace akfilc::daemon
