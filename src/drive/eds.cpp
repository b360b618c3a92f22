#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <ini.h>

#include <akfilc/drive/eds.hpp>

namespace akfilc::drive {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// CiA 306 numbers: decimal, 0x hex, or octal with a leading 0; "$NODEID+0x180" is not a limit or
// type anyone checks here, so it does not parse.
bool parse_number(const std::string& text, std::int64_t& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 0);
  if (end == text.c_str() || *end != '\0') return false;
  out = v;
  return true;
}

// "1018" -> index, "1018sub2" -> index and sub-index; false for other sections.
bool object_section(const std::string& section, std::uint16_t& index, std::uint8_t& sub,
                    bool& is_sub) {
  const std::string s = lower(section);
  if (s.size() < 4 || !std::all_of(s.begin(), s.begin() + 4, ::isxdigit)) return false;
  index = static_cast<std::uint16_t>(std::strtoul(s.substr(0, 4).c_str(), nullptr, 16));
  is_sub = false;
  sub = 0;
  if (s.size() == 4) return true;
  if (s.compare(4, 3, "sub") != 0 || s.size() == 7) return false;
  const std::string hex = s.substr(7);
  if (!std::all_of(hex.begin(), hex.end(), ::isxdigit) || hex.size() > 2) return false;
  sub = static_cast<std::uint8_t>(std::strtoul(hex.c_str(), nullptr, 16));
  is_sub = true;
  return true;
}

}  // namespace

struct EdsReader {
  Eds eds;
  std::map<std::string, std::map<std::string, std::string>> sections;  // lower-case keys
  std::string error;

  static int on_entry(void* user, const char* section, const char* name, const char* value) {
    auto* r = static_cast<EdsReader*>(user);
    r->sections[section][lower(name)] = value;
    return 1;
  }

  std::optional<std::uint32_t> device_info(const char* key) {
    auto s = sections.find("DeviceInfo");
    if (s == sections.end()) return std::nullopt;
    auto k = s->second.find(key);
    std::int64_t v = 0;
    if (k == s->second.end() || !parse_number(k->second, v)) return std::nullopt;
    return static_cast<std::uint32_t>(v);
  }

  void number(const std::string& section, const std::map<std::string, std::string>& keys,
              const char* key, std::optional<std::int64_t>& out) {
    auto k = keys.find(key);
    if (k == keys.end() || k->second.empty()) return;
    std::int64_t v = 0;
    if (!parse_number(k->second, v)) {
      throw EdsError(eds.path_ + ": [" + section + "] " + key + " = " + k->second +
                     " is not a number");
    }
    out = v;
  }

  void add(const std::string& section, const std::map<std::string, std::string>& keys) {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    bool is_sub = false;
    if (!object_section(section, index, sub, is_sub)) return;
    // A record or array ([1018] with SubNumber) holds no value itself: its sub-entries do.
    if (!is_sub && keys.count("subnumber") != 0) return;
    EdsObject o;
    o.index = index;
    o.subindex = sub;
    auto name = keys.find("parametername");
    if (name != keys.end()) o.name = name->second;
    std::optional<std::int64_t> type;
    number(section, keys, "datatype", type);
    auto access = keys.find("accesstype");
    if (!type || access == keys.end()) {
      throw EdsError(eds.path_ + ": [" + section + "] has no " +
                     (type ? "AccessType" : "DataType"));
    }
    o.data_type = static_cast<std::uint16_t>(*type);
    o.access = lower(access->second);
    number(section, keys, "lowlimit", o.low);
    number(section, keys, "highlimit", o.high);
    std::optional<std::int64_t> mappable;
    number(section, keys, "pdomapping", mappable);
    o.pdo_mapping = mappable.value_or(0) != 0;
    eds.objects_[(static_cast<std::uint32_t>(index) << 8) | sub] = o;
  }
};

Eds Eds::load(const std::string& path) {
  EdsReader r;
  r.eds.path_ = path;
  const int status = ini_parse(path.c_str(), EdsReader::on_entry, &r);
  if (status < 0) throw EdsError(path + ": cannot read the EDS file");
  if (status > 0) throw EdsError(path + ":" + std::to_string(status) + ": INI syntax error");
  for (const auto& [section, keys] : r.sections) r.add(section, keys);
  r.eds.vendor_id = r.device_info("vendornumber");
  r.eds.product_code = r.device_info("productnumber");
  r.eds.revision = r.device_info("revisionnumber");
  return r.eds;
}

const EdsObject* Eds::find(std::uint16_t index, std::uint8_t subindex) const {
  auto it = objects_.find((static_cast<std::uint32_t>(index) << 8) | subindex);
  return it == objects_.end() ? nullptr : &it->second;
}

std::size_t eds_type_size(std::uint16_t t) noexcept {
  switch (t) {
    case 0x0001:  // BOOLEAN
    case 0x0002:  // INTEGER8
    case 0x0005:  // UNSIGNED8
      return 1;
    case 0x0003:
    case 0x0006:
      return 2;
    case 0x0004:
    case 0x0007:
    case 0x0008:  // REAL32
      return 4;
    default:
      return 0;
  }
}

std::string eds_type_name(std::uint16_t t) {
  static const char* const kNames[] = {"?",         "BOOLEAN",       "INTEGER8",   "INTEGER16",
                                       "INTEGER32", "UNSIGNED8",     "UNSIGNED16", "UNSIGNED32",
                                       "REAL32",    "VISIBLE_STRING"};
  char code[16];
  std::snprintf(code, sizeof code, " (0x%04X)", t);
  return std::string(t < std::size(kNames) ? kNames[t] : "DataType") + code;
}

namespace {

std::string object_label(std::uint16_t index, std::uint8_t sub) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X:%02X", index, sub);
  return std::string(b) + " (" + object_name(index, sub) + ")";
}

// The value as the type reads it (sign-extended for the INTEGERs).
std::int64_t typed(std::uint32_t v, std::uint16_t type) {
  switch (type) {
    case 0x0002:
      return static_cast<std::int8_t>(v);
    case 0x0003:
      return static_cast<std::int16_t>(v);
    case 0x0004:
      return static_cast<std::int32_t>(v);
    default:
      return v;
  }
}

// A mapping entry written to 0x1600-0x17FF or 0x1A00-0x1BFF (CiA 301 7.5.2.36: index << 16 |
// subindex << 8 | length in bits): the object it maps, as the EDS has it.
void check_mapped(const Eds& eds, const CommissioningStep& s, std::vector<std::string>& out) {
  const bool mapping =
      (s.index >= 0x1600 && s.index < 0x1800) || (s.index >= 0x1A00 && s.index < 0x1C00);
  if (!mapping || s.subindex == 0 || s.op != CommissioningStep::Op::write || s.value == 0) return;
  const auto index = static_cast<std::uint16_t>(s.value >> 16);
  const auto sub = static_cast<std::uint8_t>(s.value >> 8);
  const unsigned bits = s.value & 0xFFU;
  const std::string what = object_label(s.index, s.subindex) + " maps " + object_label(index, sub);
  const EdsObject* o = eds.find(index, sub);
  if (o == nullptr && s.optional) return;  // left out of the mapping at bring-up
  if (o == nullptr) {
    out.push_back(what + ", which is not in the EDS");
  } else if (!o->pdo_mapping) {
    out.push_back(what + ", which the EDS does not allow in a PDO (PDOMapping=0)");
  } else if (eds_type_size(o->data_type) * 8 != bits) {
    out.push_back(what + " with " + std::to_string(bits) + " bits; its DataType is " +
                  eds_type_name(o->data_type));
  }
}

}  // namespace

std::vector<std::string> check_against_eds(const Eds& eds,
                                           const std::vector<CommissioningStep>& plan) {
  std::vector<std::string> out;
  std::vector<std::uint32_t> seen;
  for (const CommissioningStep& s : plan) {
    const bool write = s.op == CommissioningStep::Op::write;
    const std::uint32_t key =
        (static_cast<std::uint32_t>(s.index) << 8) | s.subindex | (write ? 0x80000000U : 0U);
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    seen.push_back(key);
    check_mapped(eds, s, out);
    const std::string what = object_label(s.index, s.subindex);
    const EdsObject* o = eds.find(s.index, s.subindex);
    const char* verb = write ? "akf-ilcd writes it" : "akf-ilcd reads it";
    if (o == nullptr) {
      if (!s.optional) out.push_back(what + ": not in the EDS; " + verb);
      continue;
    }
    // The size is what goes on the wire; the type name says what was meant.
    if (o->data_type != s.data_type && (write || eds_type_size(o->data_type) != s.size)) {
      out.push_back(what + ": DataType is " + eds_type_name(o->data_type) + ", akf-ilcd " +
                    (write ? "writes " : "reads ") + eds_type_name(s.data_type));
    }
    if (write ? !o->writable() : !o->readable()) {
      out.push_back(what + ": AccessType is " + o->access + "; " + verb +
                    (write ? " (needs rw, wo, rwr or rww)" : ""));
    }
    const std::int64_t v = typed(s.value, s.data_type);
    if (write && ((o->low && v < *o->low) || (o->high && v > *o->high))) {
      out.push_back(what + ": akf-ilcd writes " + std::to_string(v) + ", outside the EDS's [" +
                    (o->low ? std::to_string(*o->low) : "") + ", " +
                    (o->high ? std::to_string(*o->high) : "") + "]");
    }
  }
  return out;
}

}  // namespace akfilc::drive
