// The commissioning keys of an axis: the identity 0x1018 expected of its drive and the
// drive-specific SDO writes akf-ilcd makes at bring-up (docs/configuration.md, "Commissioning").

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "config_sections.hpp"
#include <akfilc/drive/eds.hpp>

namespace akfilc::daemon::detail {

namespace {

struct SdoType {
  const char* name;
  const char* canopen;
  std::uint8_t size;
  long lo, hi;
  std::uint16_t data_type;  // CiA 306
};
constexpr std::array<SdoType, 6> kSdoTypes = {{
    {"u8", "UNSIGNED8", 1, 0, 0xFF, 0x0005},
    {"i8", "INTEGER8", 1, -128, 127, 0x0002},
    {"u16", "UNSIGNED16", 2, 0, 0xFFFF, 0x0006},
    {"i16", "INTEGER16", 2, -32768, 32767, 0x0003},
    {"u32", "UNSIGNED32", 4, 0, 0xFFFFFFFFL, 0x0007},
    {"i32", "INTEGER32", 4, -2147483648L, 2147483647L, 0x0004},
}};

std::optional<std::uint32_t> optional_u32(YamlMap& m, const std::string& key) {
  if (!m.has(key)) return std::nullopt;
  return static_cast<std::uint32_t>(m.integer(key, 0, 0, 0xFFFFFFFFL));
}

drive::SdoWrite read_write(YamlMap& w) {
  drive::SdoWrite out;
  if (!w.has("index")) w.fail("index", "missing (expected the object's index, e.g. 0x6065)");
  out.index = static_cast<std::uint16_t>(w.integer("index", 0, 0x1000, 0xFFFF));
  out.subindex = static_cast<std::uint8_t>(w.integer("subindex", 0, 0, 0xFF));
  std::vector<std::string> names;
  for (const SdoType& t : kSdoTypes) {
    names.emplace_back(t.name);
    names.emplace_back(t.canopen);
  }
  if (!w.has("type")) w.fail("type", "missing (expected one of u8 i8 u16 i16 u32 i32)");
  const std::string type = w.choice("type", "", names);
  const SdoType* t = nullptr;
  for (const SdoType& c : kSdoTypes) {
    if (type == c.name || type == c.canopen) t = &c;
  }
  out.size = t->size;
  out.data_type = t->data_type;
  if (!w.has("value")) w.fail("value", "missing (expected the value to write)");
  const long v = w.integer("value", 0, t->lo, t->hi);
  out.value =
      static_cast<std::uint32_t>(v) & (t->size == 4 ? 0xFFFFFFFFU : (1U << (8 * t->size)) - 1);
  // The objects akf-ilcd configures itself: a second write would undo or fight its own.
  if ((out.index >= 0x1400 && out.index < 0x1C00) || out.index == 0x1006 || out.index == 0x1017 ||
      out.index == 0x1018 || out.index == 0x6060 || out.index == 0x60C2 || out.index == 0x6098) {
    w.fail("index",
           "akf-ilcd configures this object itself at bring-up (docs/configuration.md, "
           "\"Commissioning\"); it cannot be listed under sdo");
  }
  w.finish();
  return out;
}

}  // namespace

void read_axis_commissioning(YamlMap& a, AxisConfig& ax) {
  if (auto id = a.map("identity")) {
    ax.identity.vendor_id = optional_u32(*id, "vendor_id");
    ax.identity.product_code = optional_u32(*id, "product_code");
    ax.identity.revision = optional_u32(*id, "revision");
    ax.identity.serial = optional_u32(*id, "serial");
    id->finish();
  }
  for (YamlMap& w : a.list("sdo")) ax.sdo.push_back(read_write(w));
  if (a.has("eds")) {
    std::filesystem::path p(a.string("eds"));
    if (p.is_relative()) p = std::filesystem::path(a.directory()) / p;
    ax.eds = p.lexically_normal().string();
    try {
      (void)drive::Eds::load(ax.eds);  // its syntax now; its objects once the period is known
    } catch (const drive::EdsError& e) {
      a.fail("eds", e.what());
    }
  }
}

// `homing: edge` (the default), or {method, timeout, speed}: CiA 402 homing mode by method.
void read_axis_homing(YamlMap& a, AxisConfig& ax) {
  if (!a.has("homing")) return;
  if (!a.is_map("homing")) {
    (void)a.choice("homing", "edge", {"edge"});
    return;
  }
  YamlMap h = *a.map("homing");
  drive::HomingConfig& c = ax.homing;
  c.kind = drive::HomingConfig::Kind::method;
  if (!h.has("method"))
    h.fail("method", "missing (expected the CiA 402 homing method 0x6098, e.g. 19 or 37)");
  const long m = h.integer("method", 0, -128, 127);
  // CiA 402-2 10.5: 1-35 and 37 are the profile's; -128..-1 the manufacturer's; 0 is none.
  if (m == 0 || m == 36 || m > 37) {
    h.fail("method", "is " + std::to_string(m) +
                         ": not a homing method (1-35 and 37 are CiA 402's, -128..-1 the "
                         "manufacturer's; for none, leave homing out or write homing: edge)");
  }
  c.method = static_cast<std::int8_t>(m);
  c.timeout = h.number("timeout", c.timeout, Range{0.0, 600.0, true, false});
  if (h.has("speed")) {
    const double v = h.number("speed", Range{0.0, 1e3, true, false});
    const double counts = std::round(v / ax.position_step);
    if (!(counts >= 1.0 && counts <= 4294967295.0)) {
      h.fail("speed", "is " + format(v) + " m/s, " + format(counts) +
                          " counts/s at this position_step: 0x6099:01 holds 1..4294967295");
    }
    c.speed = static_cast<std::uint32_t>(counts);
  }
  h.finish();
}

namespace {

void check_identity(const drive::Eds& eds, const AxisConfig& ax, std::vector<std::string>& out) {
  const auto& want = ax.identity;
  const auto differ = [](const std::optional<std::uint32_t>& a,
                         const std::optional<std::uint32_t>& b) { return a && b && *a != *b; };
  if (differ(eds.vendor_id, want.vendor_id))
    out.push_back("[DeviceInfo] VendorNumber differs from identity.vendor_id");
  if (differ(eds.product_code, want.product_code))
    out.push_back("[DeviceInfo] ProductNumber differs from identity.product_code");
  if (differ(eds.revision, want.revision))
    out.push_back("[DeviceInfo] RevisionNumber differs from identity.revision");
}

}  // namespace

void check_eds(Reading& r, const DaemonConfig& c) {
  for (std::size_t j = 0; j < c.axes.size() && j < r.axis_maps.size(); ++j) {
    const AxisConfig& ax = c.axes[j];
    if (ax.eds.empty()) continue;
    const drive::Eds eds = drive::Eds::load(ax.eds);
    drive::CommissioningConfig cc;
    cc.node = ax.node;
    cc.period = c.trial.period;
    cc.heartbeat_producer = c.bus.heartbeat_period;
    cc.identity = ax.identity;
    cc.writes = ax.sdo;
    cc.mode = static_cast<std::int8_t>(ax.mode);
    cc.travel = axis_travel(c, j);
    cc.position_step = ax.position_step;
    std::vector<drive::CommissioningStep> plan;
    cc.homing = ax.homing;
    if (ax.homing.kind == drive::HomingConfig::Kind::method)
      plan = drive::mode_switch_plan(can::canopen::kModeHoming);  // before each trial
    const std::vector<drive::CommissioningStep> bring_up = drive::commissioning_plan(cc);
    plan.insert(plan.end(), bring_up.begin(), bring_up.end());
    std::vector<std::string> problems = drive::check_against_eds(eds, plan);
    check_identity(eds, ax, problems);
    if (problems.empty()) continue;
    std::string what = ax.eds + ": ";
    for (std::size_t k = 0; k < problems.size(); ++k) what += (k ? "; " : "") + problems[k];
    r.axis_maps[j].fail("eds", what);
  }
}

}  // namespace akfilc::daemon::detail

namespace akfilc::daemon {

std::array<std::int32_t, 2> axis_travel(const DaemonConfig& c, std::size_t j) {
  const AxisConfig& ax = c.axes[j];
  double lo = ax.x0, hi = ax.x0;
  const Eigen::MatrixXd& r = c.trial.reference.table();
  if (static_cast<Eigen::Index>(j) < r.cols()) {
    lo = std::min(lo, r.col(static_cast<Eigen::Index>(j)).minCoeff());
    hi = std::max(hi, r.col(static_cast<Eigen::Index>(j)).maxCoeff());
  }
  const auto counts = [&](double metres) {
    const double v = std::clamp(std::round(metres / ax.position_step), -2147483648.0, 2147483647.0);
    return static_cast<std::int32_t>(v);
  };
  return {counts(lo), counts(hi)};
}

}  // namespace akfilc::daemon
