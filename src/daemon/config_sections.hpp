#pragma once
// The daemon configuration's section readers (config*.cpp) and what they share. Each section is
// read by its own function; the axes, the trial and the learning sections list their keys in a
// table of SectionFields, which drives both the reading and the learning hash.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc::daemon::detail {

// Drive objects 0x6064 (position) and 0x2000 (command) are INTEGER32 counts.
inline constexpr double kInt32Max = 2147483647.0;

bool is_name(const std::string& s, std::size_t max_length);
std::string format(double v);

// A canonical byte string: every value tagged with its name, doubles as their exact bit
// patterns (a decimal rendering could round two different values to one), strings with their
// lengths (so that no two sequences of fields serialise alike).
class Canonical {
 public:
  void number(const std::string& key, double v);
  void integer(const std::string& key, long long v) { field(key, std::to_string(v)); }
  void text(const std::string& key, const std::string& v) {
    field(key, std::to_string(v.size()) + ":" + v);
  }
  const std::string& str() const { return s_; }

 private:
  void field(const std::string& key, const std::string& v) {
    s_ += key;
    s_ += '=';
    s_ += v;
    s_ += ';';
  }
  std::string s_;
};

/// One key of a section of type T: its reader (Ctx: what the section carries between keys) and,
/// if the learned state depends on it, what it adds to the learning hash.
template <class T, class Ctx>
struct SectionField {
  const char* key;
  void (*read)(YamlMap& m, T& out, Ctx& ctx);
  void (*hash)(Canonical& s, const T& in);  ///< nullptr: not part of the learned state
};

/// What the sections read earlier hand to the later ones (config.cpp explains the order).
struct Reading {
  explicit Reading(YamlMap& r) : root(r) {}
  YamlMap& root;
  std::optional<YamlMap> bus;
  std::optional<YamlMap> emcy;    ///< bus.faults.emcy, checked against the axes and N
  std::optional<YamlMap> glitch;  ///< bus.faults.glitch, likewise
  Scenario scenario;              ///< the simulated backend's
  std::vector<YamlMap> axis_maps;
  std::vector<int> plant_index;  ///< each axis's index in the scenario, -1 without one
  std::optional<YamlMap> trial;
  std::optional<YamlMap> learning;  ///< its bandwidth_hz is checked once the period is known
  bool samples_given = false;
};

void read_bus(Reading& r, DaemonConfig& c);
void read_axes(Reading& r, DaemonConfig& c);
/// An axis's identity and sdo keys (config_commissioning.cpp).
void read_axis_commissioning(YamlMap& a, AxisConfig& ax);
void read_axis_homing(YamlMap& a, AxisConfig& ax);
/// Every axis's EDS against what akf-ilcd will read and write (once the period is known).
void check_eds(Reading& r, const DaemonConfig& c);
void read_trial(Reading& r, DaemonConfig& c);
void read_learning(Reading& r, DaemonConfig& c);
/// After every section: the simulated drives and the checks of their faults and wear.
void build_simulation(Reading& r, DaemonConfig& c);

void hash_axes(Canonical& s, const std::vector<AxisConfig>& axes);
void hash_trial(Canonical& s, const TrialConfig& t);
void hash_learning(Canonical& s, const LearningConfig& l);
/// The within_trial block: its mode and every number of its table.
void hash_within_trial(Canonical& s, const std::string& prefix, const WithinTrialConfig& w);

}  // namespace akfilc::daemon::detail
