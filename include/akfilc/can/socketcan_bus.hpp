#pragma once
// The SocketCAN backend: a CAN_RAW socket on a named interface (vcan0 in tests, can0 on the
// machine), with kernel acceptance filters, error frames decoded into the bus state, and kernel
// receive timestamps (SO_TIMESTAMPNS, CLOCK_REALTIME).

#include <string>
#include <vector>

#include <akfilc/can/bus.hpp>

namespace akfilc::can {

struct SocketCanOptions {
  std::string interface = "can0";
  // CAN_RAW_FILTER: only these identifiers reach the socket (the kernel drops the rest before
  // they cost a wake-up). Empty: every frame.
  std::vector<Filter> filters;
  // CAN_RAW_ERR_FILTER: subscribe to every error class, so status() follows the controller.
  bool error_frames = true;
  // Hand error frames to receive() as well (a bus monitor wants them; a protocol does not).
  bool deliver_error_frames = false;
  // CAN_RAW_RECV_OWN_MSGS: see the frames this socket sent (off: like a real node).
  bool receive_own_frames = false;
  // SO_RCVBUF in bytes; 0 keeps the kernel default.
  int receive_buffer = 0;
};

class SocketCanBus final : public Bus {
 public:
  // Opens and binds the socket. Throws std::system_error whose what() names the interface and
  // gives the errno text, e.g. "SocketCAN interface 'can0': no such interface: No such
  // device", or "...: socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by
  // protocol" on a kernel without CAN; code() is the errno (ENODEV, EAFNOSUPPORT, ...).
  explicit SocketCanBus(SocketCanOptions options);
  ~SocketCanBus() override;

  // Non-blocking write(2); ENOBUFS (the interface's transmit queue is full) is reported as
  // resource_unavailable_try_again, like EAGAIN.
  std::error_code send(const Frame& frame) noexcept override;
  // ppoll(2) then recvmsg(2) with MSG_DONTWAIT; reads the SO_TIMESTAMPNS and SO_RXQ_OVFL control
  // messages (timestamp, running count of frames the socket dropped) into a stack buffer.
  std::error_code receive(Frame& frame, std::chrono::nanoseconds timeout) noexcept override;
  [[nodiscard]] int fd() const noexcept override { return fd_; }
  [[nodiscard]] BusStatus status() const noexcept override { return counters_.snapshot(); }
  [[nodiscard]] const std::string& interface() const noexcept { return options_.interface; }

 private:
  SocketCanOptions options_;
  int fd_ = -1;
  detail::StatusCounters counters_;
};

}  // namespace akfilc::can
