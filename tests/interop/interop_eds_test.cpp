// The shipped EDS as another CANopen stack reads it: python-canopen's canopen.import_od (run by
// od_dump.py) against our own EDS loader, the simulated drive's object dictionary and the
// objects akf-ilcd commissions. Skipped, saying why, without python-canopen or python-can.
#include <array>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <akfilc/drive/commissioning.hpp>
#include <akfilc/drive/eds.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

using namespace akfilc;
using namespace akfilc::drive;
using nlohmann::json;

namespace {

const std::string kShipped = std::string(AKFILC_SOURCE_DIR) + "/config/eds/akf-ilc-drive-sim.eds";

struct Dump {
  int status = -1;
  std::string text;
  json parsed;
  std::map<std::uint32_t, json> objects;  // index << 8 | subindex
};

std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
  return (static_cast<std::uint32_t>(index) << 8) | sub;
}

std::string label(std::uint16_t index, std::uint8_t sub) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X:%02X", index, sub);
  return b;
}

// canopen's reading of the shipped EDS for one node id (relative defaults differ per node).
const Dump& dump(unsigned node) {
  static std::map<unsigned, Dump> cache;
  auto [it, fresh] = cache.try_emplace(node);
  Dump& d = it->second;
  if (!fresh) return d;
  // No __pycache__ beside the sources (or in the read-only peer's folder).
  const auto q = [](const std::string& s) { return "'" + s + "' "; };
  const std::string cmd = "PYTHONDONTWRITEBYTECODE=1 " + q(AKFILC_INTEROP_PYTHON) +
                          q(std::string(AKFILC_INTEROP_DIR) + "/od_dump.py") +
                          q(AKFILC_SOURCE_DIR) + q(kShipped) + std::to_string(node);
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return d;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) d.text.append(buf.data(), n);
  const int st = pclose(p);
  d.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  if (d.status != 0) return d;
  d.parsed = json::parse(d.text, nullptr, false);
  if (d.parsed.is_discarded()) return d;
  for (const json& o : d.parsed["objects"])
    d.objects[key(o["index"].get<std::uint16_t>(), o["subindex"].get<std::uint8_t>())] = o;
  return d;
}

// Skips when od_dump.py did (no python-canopen, no python-can); fails on anything else.
#define REQUIRE_DUMP(d)                                                                     \
  do {                                                                                      \
    if ((d).status == 77) GTEST_SKIP() << (d).text;                                         \
    ASSERT_EQ((d).status, 0) << "od_dump.py failed:\n" << (d).text;                         \
    ASSERT_FALSE((d).parsed.is_discarded()) << "od_dump.py printed no JSON:\n" << (d).text; \
  } while (0)

const char* access_name(OdAccess a) {
  switch (a) {
    case OdAccess::ro:
      return "ro";
    case OdAccess::wo:
      return "wo";
    case OdAccess::constant:
      return "const";
    case OdAccess::rw:
      return "rw";
  }
  return "?";
}

std::optional<std::int64_t> limit(const json& o, const char* k) {
  if (!o.contains(k) || o[k].is_null()) return std::nullopt;
  return o[k].get<std::int64_t>();
}

// A number's little-endian bytes for ObjectDictionary::write.
std::uint32_t write_number(ObjectDictionary& od, const OdEntry& e, std::int64_t v) {
  std::uint8_t b[4];
  for (int i = 0; i < 4; ++i)
    b[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i));
  return od.write(e.index, e.subindex, b, od_size(e.type));
}

}  // namespace

TEST(InteropEds, PythonCanopenReadsTheShippedFileWithoutAWarning) {
  const Dump& d = dump(1);
  REQUIRE_DUMP(d);
  EXPECT_TRUE(d.parsed["warnings"].empty()) << d.parsed["warnings"].dump(1);
  const Eds eds = Eds::load(kShipped);
  EXPECT_EQ(d.parsed["vendor_number"].get<std::uint32_t>(), eds.vendor_id.value_or(0));
  EXPECT_EQ(d.parsed["product_number"].get<std::uint32_t>(), eds.product_code.value_or(0));
  EXPECT_EQ(d.parsed["revision_number"].get<std::uint32_t>(), eds.revision.value_or(0));
  EXPECT_EQ(d.parsed["vendor_number"].get<std::uint32_t>(), DriveIdentity{}.vendor_id);
  EXPECT_EQ(d.parsed["product_number"].get<std::uint32_t>(), DriveIdentity{}.product_code);
  EXPECT_EQ(d.parsed["nr_of_rxpdo"].get<int>(), 1);
  EXPECT_EQ(d.parsed["nr_of_txpdo"].get<int>(), 1);
}

TEST(InteropEds, EveryObjectIsWhatOurLoaderReads) {
  const Dump& d = dump(1);
  REQUIRE_DUMP(d);
  const Eds eds = Eds::load(kShipped);
  ASSERT_FALSE(d.objects.empty());
  for (const auto& [k, o] : d.objects) {
    const auto index = static_cast<std::uint16_t>(k >> 8);
    const auto sub = static_cast<std::uint8_t>(k & 0xFF);
    const EdsObject* ours = eds.find(index, sub);
    ASSERT_NE(ours, nullptr) << label(index, sub) << " only python-canopen reads";
    EXPECT_EQ(ours->data_type, o["data_type"].get<std::uint16_t>()) << label(index, sub);
    EXPECT_EQ(ours->access, o["access"].get<std::string>()) << label(index, sub);
    EXPECT_EQ(ours->readable(), o["readable"].get<bool>()) << label(index, sub);
    EXPECT_EQ(ours->writable(), o["writable"].get<bool>()) << label(index, sub);
    EXPECT_EQ(ours->low, limit(o, "min")) << label(index, sub);
    EXPECT_EQ(ours->high, limit(o, "max")) << label(index, sub);
  }
}

// Both node ids of config/drive-sim.yaml: the PDO COB-IDs and 0x2002 are relative ($NODEID).
class InteropDictionary : public ::testing::TestWithParam<unsigned> {};

TEST_P(InteropDictionary, TheSimulatedDriveHasExactlyTheObjectsWithTheirTypesAndPowerOnValues) {
  const unsigned node = GetParam();
  const Dump& d = dump(node);
  REQUIRE_DUMP(d);
  const ObjectDictionary od = make_drive_dictionary(node, DriveIdentity{}, 0.1);
  EXPECT_EQ(od.entries().size(), d.objects.size());
  for (const OdEntry& e : od.entries()) {
    const std::string at = label(e.index, e.subindex);
    auto it = d.objects.find(key(e.index, e.subindex));
    ASSERT_NE(it, d.objects.end()) << at << " is in the dictionary, not in the EDS";
    const json& o = it->second;
    EXPECT_EQ(o["data_type"].get<std::uint16_t>(), od_type_code(e.type)) << at;
    EXPECT_EQ(o["access"].get<std::string>(), access_name(e.access)) << at;
    // The EDS's serial number is 0: each simulated drive's is serial_base + node.
    if (e.index == 0x1018 && e.subindex == 4) continue;
    ASSERT_FALSE(o["default"].is_null()) << at << ": python-canopen read no DefaultValue";
    if (e.type == OdType::visible_string) {
      EXPECT_EQ(o["default"].get<std::string>(), e.text) << at;
    } else {
      EXPECT_EQ(o["default"].get<std::int64_t>(), e.value) << at << " (node " << node << ")";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Nodes, InteropDictionary, ::testing::Values(1U, 2U));

TEST(InteropEds, TheSimulatedDriveRefusesWhatTheEdsLimitsRefuse) {
  const Dump& d = dump(1);
  REQUIRE_DUMP(d);
  int limited = 0;
  for (const auto& [k, o] : d.objects) {
    const auto lo = limit(o, "min"), hi = limit(o, "max");
    if (!lo && !hi) continue;
    ObjectDictionary od = make_drive_dictionary(1, DriveIdentity{}, 0.1);
    const OdEntry* e = od.find(static_cast<std::uint16_t>(k >> 8), static_cast<std::uint8_t>(k));
    ASSERT_NE(e, nullptr);
    const OdEntry entry = *e;
    const std::string at = label(entry.index, entry.subindex);
    ++limited;
    // The type's own range bounds what can be sent at all.
    const auto bits = 8 * od_size(entry.type);
    const bool is_signed =
        entry.type == OdType::i8 || entry.type == OdType::i16 || entry.type == OdType::i32;
    const std::int64_t type_lo = is_signed ? -(std::int64_t{1} << (bits - 1)) : 0;
    const std::int64_t type_hi =
        is_signed ? (std::int64_t{1} << (bits - 1)) - 1 : (std::int64_t{1} << bits) - 1;
    if (lo) {
      EXPECT_EQ(write_number(od, entry, *lo), 0U) << at << " = " << *lo;
      if (*lo > type_lo) {
        EXPECT_NE(write_number(od, entry, *lo - 1), 0U) << at << " = " << *lo - 1;
      }
    }
    if (hi) {
      EXPECT_EQ(write_number(od, entry, *hi), 0U) << at << " = " << *hi;
      if (*hi < type_hi) {
        EXPECT_NE(write_number(od, entry, *hi + 1), 0U) << at << " = " << *hi + 1;
      }
    }
  }
  EXPECT_GE(limited, 3) << "0x6060, 0x6072 and 0x60C2:02 have limits";
}

TEST(InteropEds, EveryObjectAkfIlcdCommissionsHasTheTypeAndAccessItUses) {
  const Dump& d = dump(1);
  REQUIRE_DUMP(d);
  CommissioningConfig c;
  c.node = 1;
  c.writes = {{0x6065, 0, 4, 2000, 0x0007}, {0x6072, 0, 2, 1500, 0x0006}};
  std::vector<std::uint32_t> mapped;
  for (const CommissioningStep& s : commissioning_plan(c)) {
    const std::string at = label(s.index, s.subindex);
    auto it = d.objects.find(key(s.index, s.subindex));
    ASSERT_NE(it, d.objects.end()) << at << ": akf-ilcd uses it, python-canopen does not have it";
    const json& o = it->second;
    const bool write = s.op == CommissioningStep::Op::write;
    EXPECT_EQ(o["data_type"].get<std::uint16_t>(), s.data_type) << at;
    EXPECT_TRUE(o[write ? "writable" : "readable"].get<bool>()) << at;
    if (write) {
      const std::int64_t v = s.data_type == 0x0002 ? std::int64_t{static_cast<std::int8_t>(s.value)}
                                                   : std::int64_t{s.value};
      if (auto lo = limit(o, "min")) {
        EXPECT_GE(v, *lo) << at;
      }
      if (auto hi = limit(o, "max")) {
        EXPECT_LE(v, *hi) << at;
      }
      const bool map_entry = (s.index == 0x1600 || s.index == 0x1A00) && s.subindex > 0;
      if (map_entry) mapped.push_back(s.value);
    }
  }
  // Every object akf-ilcd maps is PDO-mappable with the length the mapping entry gives.
  ASSERT_EQ(mapped.size(), 5U);
  for (std::uint32_t m : mapped) {
    const auto index = static_cast<std::uint16_t>(m >> 16);
    const auto sub = static_cast<std::uint8_t>((m >> 8) & 0xFF);
    auto it = d.objects.find(key(index, sub));
    ASSERT_NE(it, d.objects.end()) << label(index, sub);
    EXPECT_TRUE(it->second["pdo_mappable"].get<bool>()) << label(index, sub) << " is mapped";
    EXPECT_EQ(8 * eds_type_size(it->second["data_type"].get<std::uint16_t>()), m & 0xFF)
        << label(index, sub);
  }
}
