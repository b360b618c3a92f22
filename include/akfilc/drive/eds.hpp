#pragma once
// Electronic data sheets (CiA 306, INI syntax read with inih): the objects a drive says it has,
// with their data type, access type and limits, and the check that every object akf-ilcd's
// commissioning reads or writes is there with the type and access it needs.

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <akfilc/drive/commissioning.hpp>

namespace akfilc::drive {

struct EdsObject {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::string name;                       ///< ParameterName
  std::uint16_t data_type = 0;            ///< DataType (0x0007 UNSIGNED32, ...)
  std::string access;                     ///< AccessType, lower case: ro, wo, rw, rwr, rww, const
  std::optional<std::int64_t> low, high;  ///< LowLimit, HighLimit
  bool pdo_mapping = false;               ///< PDOMapping=1: the object may be mapped into a PDO
  bool readable() const { return access != "wo"; }
  bool writable() const {
    return access == "rw" || access == "wo" || access == "rwr" || access == "rww";
  }
};

/// A file that is not an EDS (unreadable, INI syntax error, an object without DataType or
/// AccessType, a number that is not one): the file, the line or section, what is wrong.
class EdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Eds {
 public:
  /// Parses the file. Throws EdsError.
  static Eds load(const std::string& path);
  const std::string& path() const { return path_; }
  /// The object, or nullptr. A VAR object without sub-entries is its sub-index 0.
  const EdsObject* find(std::uint16_t index, std::uint8_t subindex) const;
  /// [DeviceInfo] VendorNumber, ProductNumber, RevisionNumber, if given.
  std::optional<std::uint32_t> vendor_id, product_code, revision;

 private:
  std::string path_;
  std::map<std::uint32_t, EdsObject> objects_;  // index << 8 | subindex
  friend struct EdsReader;
};

/// The size in bytes of a CiA 306 DataType (0 for types without a fixed size, e.g. strings).
std::size_t eds_type_size(std::uint16_t data_type) noexcept;
/// Its name: "UNSIGNED16 (0x0006)".
std::string eds_type_name(std::uint16_t data_type);

/// Each problem of the plan against the EDS, one line each: "0x60C2:02 (interpolation time
/// index): DataType is UNSIGNED8 (0x0005), akf-ilcd writes INTEGER8 (0x0002)". Every object a
/// PDO mapping entry names must be there, mappable, with the entry's length. Empty: fine.
std::vector<std::string> check_against_eds(const Eds& eds,
                                           const std::vector<CommissioningStep>& plan);

}  // namespace akfilc::drive
