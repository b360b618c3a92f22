#include <algorithm>
#include <utility>

#include <akfilc/can/sdo.hpp>
#include <akfilc/simulation/object_dictionary.hpp>

namespace akfilc::drive {

namespace abort_code = can::canopen::sdo_abort_code;

std::size_t od_size(OdType t) noexcept {
  switch (t) {
    case OdType::u8:
    case OdType::i8:
      return 1;
    case OdType::u16:
    case OdType::i16:
      return 2;
    case OdType::u32:
    case OdType::i32:
      return 4;
    case OdType::visible_string:
      return 0;
  }
  return 0;
}

const char* od_type_name(OdType t) noexcept {
  switch (t) {
    case OdType::u8:
      return "UNSIGNED8";
    case OdType::i8:
      return "INTEGER8";
    case OdType::u16:
      return "UNSIGNED16";
    case OdType::i16:
      return "INTEGER16";
    case OdType::u32:
      return "UNSIGNED32";
    case OdType::i32:
      return "INTEGER32";
    case OdType::visible_string:
      return "VISIBLE_STRING";
  }
  return "?";
}

std::uint16_t od_type_code(OdType t) noexcept {
  switch (t) {
    case OdType::i8:
      return 0x0002;
    case OdType::i16:
      return 0x0003;
    case OdType::i32:
      return 0x0004;
    case OdType::u8:
      return 0x0005;
    case OdType::u16:
      return 0x0006;
    case OdType::u32:
      return 0x0007;
    case OdType::visible_string:
      return 0x0009;
  }
  return 0;
}

namespace {

bool is_signed(OdType t) noexcept {
  return t == OdType::i8 || t == OdType::i16 || t == OdType::i32;
}

void type_range(OdType t, std::int64_t& lo, std::int64_t& hi) noexcept {
  const std::size_t bits = 8 * od_size(t);
  if (is_signed(t)) {
    lo = -(std::int64_t{1} << (bits - 1));
    hi = (std::int64_t{1} << (bits - 1)) - 1;
  } else {
    lo = 0;
    hi = (std::int64_t{1} << bits) - 1;
  }
}

// The little-endian bytes of a write as the entry's type (sign-extended for signed types).
std::int64_t as_value(OdType t, const std::uint8_t* data, std::size_t n) noexcept {
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < n; ++i) u |= static_cast<std::uint64_t>(data[i]) << (8 * i);
  if (is_signed(t) && n > 0 && (data[n - 1] & 0x80) != 0) u |= ~std::uint64_t{0} << (8 * n);
  return static_cast<std::int64_t>(u);
}

}  // namespace

void ObjectDictionary::add(OdEntry e) {
  entries_.push_back(std::move(e));
}

void ObjectDictionary::add_number(std::uint16_t index, std::uint8_t sub, OdType type,
                                  OdAccess access, std::int64_t value) {
  OdEntry e{index, sub, type, access, 0, 0, value, {}, 0};
  type_range(type, e.min, e.max);
  add(std::move(e));
}

const OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) const noexcept {
  for (const OdEntry& e : entries_) {
    if (e.index == index && e.subindex == sub) return &e;
  }
  return nullptr;
}

OdEntry* ObjectDictionary::find_mutable(std::uint16_t index, std::uint8_t sub) noexcept {
  return const_cast<OdEntry*>(std::as_const(*this).find(index, sub));
}

std::int64_t ObjectDictionary::get(std::uint16_t index, std::uint8_t sub) const noexcept {
  const OdEntry* e = find(index, sub);
  return e ? e->value : 0;
}

void ObjectDictionary::set(std::uint16_t index, std::uint8_t sub, std::int64_t value) noexcept {
  if (OdEntry* e = find_mutable(index, sub)) e->value = value;
}

std::uint32_t ObjectDictionary::missing(std::uint16_t index) const noexcept {
  const bool any = std::any_of(entries_.begin(), entries_.end(),
                               [&](const OdEntry& e) { return e.index == index; });
  return any ? abort_code::kNoSubindex : abort_code::kNoObject;
}

std::uint32_t ObjectDictionary::read(std::uint16_t index, std::uint8_t sub,
                                     std::vector<std::uint8_t>& out) const {
  const OdEntry* e = find(index, sub);
  if (e == nullptr) return missing(index);
  if (e->access == OdAccess::wo) return abort_code::kWriteOnly;
  out.clear();
  if (e->type == OdType::visible_string) {
    out.assign(e->text.begin(), e->text.end());
    return 0;
  }
  const auto u = static_cast<std::uint64_t>(e->value);
  for (std::size_t i = 0; i < od_size(e->type); ++i)
    out.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
  return 0;
}

std::uint32_t ObjectDictionary::write(std::uint16_t index, std::uint8_t sub,
                                      const std::uint8_t* data, std::size_t n) {
  OdEntry* e = find_mutable(index, sub);
  if (e == nullptr) return missing(index);
  if (e->access == OdAccess::ro || e->access == OdAccess::constant) return abort_code::kReadOnly;
  if (e->type == OdType::visible_string) {
    if (n > e->max_length) return abort_code::kLengthTooHigh;
    e->text.assign(reinterpret_cast<const char*>(data), n);
    return 0;
  }
  const std::size_t size = od_size(e->type);
  if (n > size) return abort_code::kLengthTooHigh;
  if (n < size) return abort_code::kLengthTooLow;
  const std::int64_t v = as_value(e->type, data, n);
  if (v > e->max) return abort_code::kValueTooHigh;
  if (v < e->min) return abort_code::kValueTooLow;
  if (check_ != nullptr) {
    if (const std::uint32_t veto = check_(*this, *e, v); veto != 0) return veto;
  }
  e->value = v;
  return 0;
}

}  // namespace akfilc::drive
