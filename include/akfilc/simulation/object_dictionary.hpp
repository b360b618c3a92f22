#pragma once
// The object dictionary of a simulated drive node (CiA 301 section 7.4): entries with a data
// type, an access type and a value range, read and written by SDO with the abort codes a real
// drive answers (no object, no sub-index, read-only, write-only, wrong length, out of range).
// The node's own logic reads and writes its entries directly (get/set) and may veto writes
// (PDO mapping rules) through a check the owner installs.

#include <cstdint>
#include <string>
#include <vector>

namespace akfilc::drive {

enum class OdType : std::uint8_t { u8, i8, u16, i16, u32, i32, visible_string };
enum class OdAccess : std::uint8_t { ro, wo, rw, constant };

struct OdEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  OdType type = OdType::u32;
  OdAccess access = OdAccess::rw;
  std::int64_t min = 0;  ///< numbers: the range a write must be in
  std::int64_t max = 0;
  std::int64_t value = 0;      ///< numbers
  std::string text;            ///< visible strings
  std::size_t max_length = 0;  ///< visible strings a write may set
};

class ObjectDictionary {
 public:
  /// A write's veto: 0 to accept, else the SDO abort code.
  using WriteCheck = std::uint32_t (*)(const ObjectDictionary& od, const OdEntry& entry,
                                       std::int64_t value);

  void add(OdEntry e);
  /// Numbers of the full range of their type (rw unless told).
  void add_number(std::uint16_t index, std::uint8_t sub, OdType type, OdAccess access,
                  std::int64_t value);
  void set_write_check(WriteCheck check) { check_ = check; }

  const OdEntry* find(std::uint16_t index, std::uint8_t sub) const noexcept;
  const std::vector<OdEntry>& entries() const noexcept { return entries_; }
  std::int64_t get(std::uint16_t index, std::uint8_t sub) const noexcept;
  void set(std::uint16_t index, std::uint8_t sub, std::int64_t value) noexcept;

  /// SDO upload: the bytes of the entry (little-endian), or an abort code (`out` untouched).
  std::uint32_t read(std::uint16_t index, std::uint8_t sub, std::vector<std::uint8_t>& out) const;
  /// SDO download: 0, or the abort code (the entry is unchanged).
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, const std::uint8_t* data,
                      std::size_t n);

 private:
  OdEntry* find_mutable(std::uint16_t index, std::uint8_t sub) noexcept;
  std::uint32_t missing(std::uint16_t index) const noexcept;
  std::vector<OdEntry> entries_;
  WriteCheck check_ = nullptr;
};

/// The size in bytes of a number type (0 for strings).
std::size_t od_size(OdType t) noexcept;
/// CANopen's name of a data type ("UNSIGNED16") and its EDS DataType code (0x0006).
const char* od_type_name(OdType t) noexcept;
std::uint16_t od_type_code(OdType t) noexcept;

}  // namespace akfilc::drive
