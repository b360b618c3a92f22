#pragma once
// The systemd side of sd_notify, for tests: an AF_UNIX datagram socket bound in a fresh
// temporary folder (a short path: sun_path holds 108 bytes), read by a thread that stamps each
// assignment with the time it arrived and the sender's pid (SO_PASSCRED, as systemd checks it
// for NotifyAccess=main).

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <poll.h>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace akfilc::test {

class NotifySocket {
 public:
  using Clock = std::chrono::steady_clock;
  struct Message {
    std::string text;  ///< one assignment, e.g. "WATCHDOG=1"
    Clock::time_point at;
    pid_t pid = -1;  ///< of the sender, from its credentials
  };

  NotifySocket() {
    char dir[] = "/tmp/akfilc-notify-XXXXXX";
    if (mkdtemp(dir) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = dir;
    path_ = dir_ + "/notify";
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
      throw std::runtime_error("bind " + path_ + ": " + std::strerror(errno));
    const int on = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_PASSCRED, &on, sizeof on);
    reader_ = std::thread([this] { read_loop(); });
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  ~NotifySocket() {
    stop_ = true;
    reader_.join();
    ::close(fd_);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  const std::string& path() const { return path_; }

  std::vector<Message> messages() const {
    std::lock_guard<std::mutex> lock(m_);
    return messages_;
  }
  /// The messages whose text starts with `prefix` ("WATCHDOG=1", "STATUS=trial ").
  std::vector<Message> matching(const std::string& prefix) const {
    std::vector<Message> out;
    for (const auto& m : messages()) {
      if (m.text.rfind(prefix, 0) == 0) out.push_back(m);
    }
    return out;
  }

 private:
  void read_loop() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(ucred))];
      iovec iov{buf, sizeof buf};
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
      if (n < 0) continue;
      const auto now = Clock::now();
      pid_t pid = -1;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_CREDENTIALS) {
          ucred cred{};
          std::memcpy(&cred, CMSG_DATA(c), sizeof cred);
          pid = cred.pid;
        }
      }
      // One datagram may carry several newline-separated assignments.
      std::istringstream in(std::string(buf, static_cast<std::size_t>(n)));
      std::lock_guard<std::mutex> lock(m_);
      for (std::string line; std::getline(in, line);) {
        if (!line.empty()) messages_.push_back({line, now, pid});
      }
    }
  }

  std::string dir_, path_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread reader_;
  mutable std::mutex m_;
  std::vector<Message> messages_;
};

/// Sets the variables systemd gives a Type=notify service with WatchdogSec, for the lifetime of
/// the object (then removes them again, so that no other test sees them).
class NotifyEnvironment {
 public:
  NotifyEnvironment(const std::string& socket, long watchdog_usec) {
    ::setenv("NOTIFY_SOCKET", socket.c_str(), 1);
    if (watchdog_usec > 0) {
      ::setenv("WATCHDOG_USEC", std::to_string(watchdog_usec).c_str(), 1);
    } else {
      ::unsetenv("WATCHDOG_USEC");
    }
    ::unsetenv("WATCHDOG_PID");
  }
  NotifyEnvironment(const NotifyEnvironment&) = delete;
  NotifyEnvironment& operator=(const NotifyEnvironment&) = delete;
  ~NotifyEnvironment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
};

inline double seconds(NotifySocket::Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace akfilc::test
