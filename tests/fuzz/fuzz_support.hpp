#pragma once
// What the file-based fuzz targets share: a temporary directory per process, made on first use,
// reused for every input and removed at exit, and a cheap rewrite of a file in it.
//
// The directory is on /dev/shm where that is a writable directory (tmpfs): on ext4, rewriting a
// file from scratch every run makes the kernel flush it (auto_da_alloc), which cost about 3 ms
// per input, ten times the work being fuzzed. Elsewhere it is in temp_directory_path().

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace akfilc::fuzz {

[[noreturn]] inline void die(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

inline const std::filesystem::path& work_dir(const char* prefix) {
  namespace fs = std::filesystem;
  static const fs::path dir = [prefix] {
    const fs::path shm = "/dev/shm";
    const fs::path base = ::access(shm.c_str(), W_OK) == 0 ? shm : fs::temp_directory_path();
    std::string tmpl = (base / (std::string(prefix) + "-XXXXXX")).string();
    if (::mkdtemp(tmpl.data()) == nullptr) die(std::string("mkdtemp: ") + std::strerror(errno));
    return fs::path(tmpl);
  }();
  static const bool cleanup = [] {
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    });
    return true;
  }();
  (void)cleanup;
  return dir;
}

// Replaces the file's content with the bytes (written in place, then cut to length).
inline void write_file(const std::filesystem::path& path, const std::uint8_t* data,
                       std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) die("open " + path.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) die("write " + path.string() + ": " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  if (::ftruncate(fd, static_cast<off_t>(size)) != 0) {
    die("truncate " + path.string() + ": " + std::strerror(errno));
  }
  ::close(fd);
}

}  // namespace akfilc::fuzz
