#pragma once
// The object dictionary of one simulated drive node (docs/can-protocol.md, "Object dictionary
// of the simulated drive"), and the SDO server that answers for it.

#include <array>
#include <cstdint>
#include <vector>

#include <akfilc/can/canopen.hpp>
#include <akfilc/simulation/drive_sim_config.hpp>
#include <akfilc/simulation/object_dictionary.hpp>

namespace akfilc::drive {

inline constexpr std::uint32_t kPdoInvalid = 1U << 31;  ///< PDO COB-ID bit 31: not valid
inline constexpr std::uint32_t kPdoNoRtr = 1U << 30;    ///< PDO COB-ID bit 30: no RTR allowed
/// Manufacturer object 0x2002:00, the node's own id (read-only), so that the PDO rules can name
/// the node's COB-IDs.
inline constexpr std::uint16_t kNodeIdObject = 0x2002;

/// software_limits: 0x607D:01/02 at power-on [counts] (both 0: none); si_unit_position: 0x60A8
/// (0xFA010000: a micrometre a count; 0: no unit, for a step that is no power of ten of a metre).
ObjectDictionary make_drive_dictionary(unsigned node, const DriveIdentity& identity,
                                       double heartbeat_period,
                                       std::array<std::int32_t, 2> software_limits = {},
                                       std::uint32_t si_unit_position = 0xFA010000);

/// An SDO server over a dictionary: expedited and segmented transfers, one at a time, with the
/// faults of DriveFaults::Sdo for this node.
class SdoServer {
 public:
  SdoServer() = default;
  SdoServer(unsigned node, std::vector<DriveFaults::Sdo> faults);

  /// A request from the client: the response, if any. `written` is set to the object a
  /// completed download changed (index << 8 | subindex), else 0.
  std::optional<can::Frame> on_request(const can::canopen::Sdo& request, ObjectDictionary& od,
                                       std::uint32_t& written);

 private:
  const DriveFaults::Sdo* fault_for(std::uint16_t index, std::uint8_t sub) const noexcept;
  can::Frame abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code);
  std::optional<can::Frame> initiate_upload(const can::canopen::Sdo& r, const ObjectDictionary& od);
  std::optional<can::Frame> initiate_download(const can::canopen::Sdo& r, ObjectDictionary& od,
                                              std::uint32_t& written);
  std::optional<can::Frame> upload_segment(const can::canopen::Sdo& r);
  std::optional<can::Frame> download_segment(const can::canopen::Sdo& r, ObjectDictionary& od,
                                             std::uint32_t& written);

  std::uint8_t node_ = 1;
  std::vector<DriveFaults::Sdo> faults_;
  enum class Transfer : std::uint8_t { none, upload, download } transfer_ = Transfer::none;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::vector<std::uint8_t> buffer_;
  std::size_t at_ = 0;
  std::size_t size_ = 0;
  bool toggle_ = false;
};

}  // namespace akfilc::drive
