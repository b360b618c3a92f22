#include <cerrno>
#include <cstring>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <system_error>
#include <unistd.h>

#include <akfilc/can/socketcan_bus.hpp>

namespace akfilc::can {

namespace {

static_assert(error_class::kBusOff == CAN_ERR_BUSOFF && error_class::kCounters == CAN_ERR_CNT &&
                  error_class::kController == CAN_ERR_CRTL &&
                  error_class::kRestarted == CAN_ERR_RESTARTED,
              "bus.hpp's error classes must be the kernel's");
static_assert(controller_error::kRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW &&
                  controller_error::kTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
                  controller_error::kActive == CAN_ERR_CRTL_ACTIVE,
              "bus.hpp's controller error bits must be the kernel's");

std::error_code last_error() noexcept {
  return {errno, std::system_category()};
}

// The socket, closed again if the constructor throws half-way.
struct FdGuard {
  int fd;
  ~FdGuard() {
    if (fd >= 0) {
      ::close(fd);
    }
  }
};

can_frame to_kernel(const Frame& f) noexcept {
  can_frame cf{};
  cf.can_id = f.id;
  if (f.extended) {
    cf.can_id |= CAN_EFF_FLAG;
  }
  if (f.remote) {
    cf.can_id |= CAN_RTR_FLAG;
  }
  if (f.error) {
    cf.can_id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  }
  cf.len = f.dlc;
  std::memcpy(cf.data, f.data.data(), sizeof cf.data);
  return cf;
}

Frame from_kernel(const can_frame& cf) noexcept {
  Frame f;
  f.error = (cf.can_id & CAN_ERR_FLAG) != 0;
  f.extended = !f.error && (cf.can_id & CAN_EFF_FLAG) != 0;
  f.remote = !f.error && (cf.can_id & CAN_RTR_FLAG) != 0;
  f.id = f.error ? (cf.can_id & CAN_ERR_MASK)
                 : (cf.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
  f.dlc = cf.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : cf.len;
  std::memcpy(f.data.data(), cf.data, sizeof cf.data);
  return f;
}

}  // namespace

SocketCanBus::SocketCanBus(SocketCanOptions options) : options_(std::move(options)) {
  const std::string& name = options_.interface;
  const auto fail = [&name](const std::string& what, std::error_code ec) {
    throw std::system_error(ec, "SocketCAN interface '" + name + "': " + what);
  };
  if (name.empty() || name.size() >= IFNAMSIZ) {
    fail("not an interface name (1 to " + std::to_string(IFNAMSIZ - 1) + " characters)",
         std::make_error_code(std::errc::invalid_argument));
  }
  FdGuard sock{::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW)};
  if (sock.fd < 0) {
    fail("socket(PF_CAN, SOCK_RAW, CAN_RAW)", last_error());
  }

  const unsigned index = ::if_nametoindex(name.c_str());
  if (index == 0) {
    fail("no such interface", last_error());
  }

  const auto set = [&](int level, int option, const void* value, socklen_t size, const char* what) {
    if (::setsockopt(sock.fd, level, option, value, size) != 0) {
      fail(what, last_error());
    }
  };
  if (!options_.filters.empty()) {
    // The kernel's default is to accept everything; an empty CAN_RAW_FILTER would accept
    // nothing, so only a non-empty list is installed.
    std::vector<can_filter> filters;
    filters.reserve(options_.filters.size());
    for (const Filter& f : options_.filters) {
      filters.push_back({f.id | (f.extended ? CAN_EFF_FLAG : 0U), f.mask | CAN_EFF_FLAG});
    }
    set(SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
        static_cast<socklen_t>(filters.size() * sizeof(can_filter)), "setsockopt(CAN_RAW_FILTER)");
  }
  if (options_.error_frames) {
    const can_err_mask_t all = CAN_ERR_MASK;
    set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &all, sizeof all, "setsockopt(CAN_RAW_ERR_FILTER)");
  }
  const int own = options_.receive_own_frames ? 1 : 0;
  set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  const int on = 1;
  // Nanosecond receive timestamps; microsecond ones where a kernel lacks them.
  if (::setsockopt(sock.fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    set(SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on, "setsockopt(SO_TIMESTAMP)");
  }
  // A running count of frames the socket dropped for want of buffer, with each frame.
  set(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "setsockopt(SO_RXQ_OVFL)");
  if (options_.receive_buffer > 0) {
    set(SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer, sizeof options_.receive_buffer,
        "setsockopt(SO_RCVBUF)");
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(sock.fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    fail("bind (is it a CAN interface?)", last_error());
  }
  fd_ = sock.fd;
  sock.fd = -1;
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

std::error_code SocketCanBus::send(const Frame& frame) noexcept {
  if (!frame.valid()) {
    counters_.count_send_failure();
    return std::make_error_code(std::errc::invalid_argument);
  }
  const can_frame cf = to_kernel(frame);
  const auto n = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    counters_.count_sent();
    return {};
  }
  const int err = n < 0 ? errno : EIO;
  counters_.count_send_failure();
  // ENOBUFS is how a full device transmit queue shows on CAN sockets: the same "try again"
  // for the caller as EAGAIN.
  if (err == ENOBUFS || err == EAGAIN) {
    return std::make_error_code(std::errc::resource_unavailable_try_again);
  }
  return {err, std::system_category()};
}

std::error_code SocketCanBus::receive(Frame& frame, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    // Room for SCM_TIMESTAMPNS (or SCM_TIMESTAMP) and SO_RXQ_OVFL; on the stack, no allocation.
    alignas(cmsghdr) unsigned char
        control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const auto n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof cf)) {
      Frame f = from_kernel(cf);
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) {
          continue;
        }
        if (c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          f.timestamp = FrameClock::time_point(std::chrono::duration_cast<FrameClock::duration>(
              std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec)));
        } else if (c->cmsg_type == SCM_TIMESTAMP) {
          timeval tv{};
          std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
          f.timestamp = FrameClock::time_point(std::chrono::duration_cast<FrameClock::duration>(
              std::chrono::seconds(tv.tv_sec) + std::chrono::microseconds(tv.tv_usec)));
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t dropped = 0;
          std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
          counters_.set_rx_dropped(dropped);
        }
      }
      if (f.error) {
        counters_.apply_error_frame(f);
        if (!options_.deliver_error_frames) {
          continue;
        }
      } else {
        counters_.count_received();
      }
      frame = f;
      return {};
    }
    if (n >= 0) {
      continue;  // not a classic CAN frame (CAN FD is not enabled): skip it
    }
    if (errno == EINTR) {
      continue;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      return last_error();
    }

    if (const std::error_code ec = detail::wait_readable(fd_, deadline)) {
      return ec;
    }
  }
}

}  // namespace akfilc::can
