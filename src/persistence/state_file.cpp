// The learned-state file on disk: the atomic replace (temporary file, fsync, rename, fsync of the
// directory) and the load that refuses what is not a faithful state. The bytes are encoded and
// decoded in state_format.cpp.

#include <cerrno>
#include <csignal>
#include <dirent.h>
#include <fcntl.h>
#include <filesystem>
#include <mutex>
#include <sys/stat.h>
#include <system_error>
#include <unistd.h>

#include "state_format_detail.hpp"
#include <akfilc/persistence/state_file.hpp>

namespace akfilc::persistence {
namespace {

constexpr const char* kFileName = "learning_state.bin";
constexpr const char* kTmpInfix = ".tmp-";

std::string errno_text(int err) {
  return std::generic_category().message(err);
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  // close() can report the write error of a delayed write-back; it must not be lost.
  int close() {
    const int rc = ::close(fd_);
    fd_ = -1;
    return rc;
  }

 private:
  int fd_;
};

[[noreturn]] void fail(const std::string& what, const std::string& path, int err) {
  throw StateError("state: cannot " + what + " '" + path + "': " + errno_text(err));
}

void write_all(int fd, const std::uint8_t* p, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      fail("write", path, errno);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

// A rename or a new directory entry is durable only once the directory holding it is synced.
void fsync_dir(const std::string& dir) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) fail("open directory", dir, errno);
  if (::fsync(fd.get()) != 0) fail("fsync directory", dir, errno);
}

// Creates the state directory and any missing parents, syncing each parent that gained an entry.
void make_dirs(std::filesystem::path dir) {
  if (dir.filename().empty() && dir.has_parent_path()) dir = dir.parent_path();  // "a/b/"
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) fail("use as state directory", dir.string(), ENOTDIR);
    return;
  }
  if (errno != ENOENT) fail("access state directory", dir.string(), errno);
  std::filesystem::path parent = dir.parent_path();
  if (parent.empty()) parent = ".";
  if (dir.has_parent_path() && dir.parent_path() != dir) make_dirs(parent);
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    fail("create state directory", dir.string(), errno);
  }
  fsync_dir(parent.string());
}

// Removes `<file>.tmp-<pid>` files whose writer is gone. A live pid (another process, wrongly
// sharing the directory, or a reused pid) keeps its file: deleting a file someone is writing
// would be worse than leaving a stray one. Best effort: the save already succeeded.
void remove_stale_tmp_files(const std::string& dir) {
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return;
  const std::string prefix = std::string(kFileName) + kTmpInfix;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid()) continue;
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) {
      ::unlinkat(::dirfd(d), name.c_str(), 0);
    }
  }
  ::closedir(d);
}

std::mutex& save_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

std::string state_path(const std::string& state_dir) {
  return (std::filesystem::path(state_dir) / kFileName).string();
}

void save_state(const std::string& state_dir, const LearningState& state) {
  if (state.format_version != kStateFormatVersion) {
    throw StateError("state: cannot write format version " + std::to_string(state.format_version) +
                     " to '" + state_path(state_dir) + "'; this build writes version " +
                     std::to_string(kStateFormatVersion));
  }
  const std::string path = state_path(state_dir);
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_state(state);
  } catch (const StateError& e) {
    throw StateError(std::string(e.what()) + "; not written to '" + path + "'");
  }
  const std::string dir = state_dir.empty() ? "." : state_dir;  // as state_path resolves it
  // One temporary name per process, so two threads must not interleave on it.
  const std::lock_guard lock(save_mutex());
  make_dirs(dir);
  const std::string tmp = path + kTmpInfix + std::to_string(::getpid());
  {
    // O_TRUNC, not O_EXCL: a leftover of an earlier process with our pid (a daemon that is always
    // pid 1 in its container) is ours to overwrite. O_NOFOLLOW: never write through a symlink.
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644));
    if (fd.get() < 0) fail("create", tmp, errno);
    try {
      write_all(fd.get(), bytes.data(), bytes.size(), tmp);
      if (::fsync(fd.get()) != 0) fail("fsync", tmp, errno);
      if (fd.close() != 0) fail("close", tmp, errno);
      if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        throw StateError("state: cannot rename '" + tmp + "' to '" + path +
                         "': " + errno_text(err));
      }
    } catch (...) {
      ::unlink(tmp.c_str());
      throw;
    }
  }
  fsync_dir(dir);
  remove_stale_tmp_files(dir);
}

LoadResult load_state(const std::string& state_dir, std::uint64_t expected_hash) {
  LoadResult result;
  const std::string path = state_path(state_dir);
  auto refuse = [&](const std::string& why) {
    result.status = LoadStatus::refused;
    result.message = "state file '" + path + "': " + why;
    return result;
  };

  Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno == ENOENT) {
      result.status = LoadStatus::absent;
      return result;
    }
    return refuse("cannot open: " + errno_text(errno));
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return refuse("cannot stat: " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) return refuse("not a regular file");
  if (static_cast<std::uint64_t>(st.st_size) > kMaxStateFileBytes) {
    return refuse("unreasonably large (" + std::to_string(st.st_size) + " bytes, limit " +
                  std::to_string(kMaxStateFileBytes) + ")");
  }
  // The file is only ever replaced by rename, never rewritten in place, so st_size is its size;
  // the one extra byte asked for tells if it was appended to anyway (then it is not ours).
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(st.st_size) + 1);
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + got, bytes.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      return refuse("cannot read: " + errno_text(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got == bytes.size()) return refuse("changed size while being read");
  bytes.resize(got);

  std::string error;
  if (!parse_state(bytes.data(), bytes.size(), result.state, error)) {
    result.state = LearningState{};
    return refuse(error);
  }
  if (result.state.config_hash != expected_hash) {
    const std::string file_hash = detail::hex(result.state.config_hash, 16);
    result.state = LearningState{};
    return refuse("written for configuration hash " + file_hash +
                  ", but the current configuration hashes to " + detail::hex(expected_hash, 16) +
                  "; learned state does not carry over to another configuration (move the file "
                  "away to start learning from trial 0)");
  }
  result.status = LoadStatus::loaded;
  result.message.clear();
  return result;
}

}  // namespace akfilc::persistence
