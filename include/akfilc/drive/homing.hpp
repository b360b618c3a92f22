#pragma once
// Homing one axis before each trial (docs/can-protocol.md, "Homing and SYNC #0"), one of:
//   edge:   a rising edge of controlword bit 4 in the cyclic mode (manufacturer-specific: the
//           simulated drives home to x0 and start their plant's next trial); the master sends it
//           once every method axis is homed.
//   method: CiA 402 homing mode (CiA 402-2 section 10). 0x6060 = 6 by SDO (0x6061 read back),
//           then controlword bit 4 rising starts the method written to 0x6098 at bring-up; the
//           statusword tells homing attained (bits 12 and 10) or error (bit 13); then the cyclic
//           mode back by SDO. The whole of it is bounded by a timeout.
// The SDO plans are built at construction: the per-tick calls need no allocation.

#include <cstdint>
#include <optional>

#include <akfilc/can/canopen.hpp>
#include <akfilc/drive/commissioning.hpp>
#include <akfilc/drive/sdo_client.hpp>
#include <akfilc/drive/sdo_failure.hpp>

namespace akfilc::drive {

class AxisHoming {
 public:
  enum class Status : std::uint8_t { idle, pending, done, failed };
  enum class Failure : std::uint8_t { none, sdo, error, timeout };

  AxisHoming() = default;
  AxisHoming(std::uint8_t node, std::int8_t cyclic_mode, HomingConfig config, SdoTiming timing);

  /// Starts a homing by method (an edge axis has nothing to do and is done at once).
  void begin(double now) noexcept;
  /// Time passes: the SDO requests of the mode switches, the timeout.
  std::optional<can::Frame> on_time(double now) noexcept;
  std::optional<can::Frame> on_response(const can::canopen::Sdo& s, double now) noexcept;
  /// The statusword of a TPDO1 that answered the last SYNC.
  void on_feedback(std::uint16_t statusword, double now) noexcept;

  /// Controlword bit 4 set while the drive is asked to home.
  std::uint16_t controlword() const noexcept;
  /// The controlword went out (RPDO1): from now on the drive has the start edge.
  void commanded() noexcept { edge_sent_ = step_ == Step::homing; }
  /// SYNC keeps the drive's TPDO1 (its statusword) coming while it homes.
  bool wants_sync() const noexcept { return step_ == Step::homing; }
  Status status() const noexcept;
  bool by_method() const noexcept { return cfg_.kind == HomingConfig::Kind::method; }
  Failure failure() const noexcept { return failure_; }
  const SdoFailure& sdo_failure() const noexcept { return sdo_failure_; }
  std::uint16_t statusword() const noexcept { return statusword_; }
  double timeout() const noexcept { return cfg_.timeout; }

 private:
  enum class Step : std::uint8_t { idle, to_homing_mode, homing, to_cyclic_mode, done, failed };
  Commissioning* mode_switch() noexcept;  ///< the mode switch in progress, if any
  void after_transfer() noexcept;
  void fail(Failure f) noexcept;

  HomingConfig cfg_;
  Commissioning to_homing_;
  Commissioning to_cyclic_;
  Step step_ = Step::idle;
  Failure failure_ = Failure::none;
  SdoFailure sdo_failure_;
  double started_ = 0.0;
  bool edge_sent_ = false;
  int replies_ = 0;  ///< TPDO1s since the start edge
  std::uint16_t statusword_ = 0;
};

}  // namespace akfilc::drive
