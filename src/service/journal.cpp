#include "akfilc/service/journal.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <sys/stat.h>

namespace akfilc::service {

bool is_journal_stream(const char* journal_stream, int fd) noexcept {
  if (journal_stream == nullptr) return false;
  std::uintmax_t dev = 0, ino = 0;
  int used = 0;
  if (std::sscanf(journal_stream, "%" SCNuMAX ":%" SCNuMAX "%n", &dev, &ino, &used) != 2 ||
      journal_stream[used] != '\0')
    return false;
  struct stat st {};
  if (fstat(fd, &st) != 0) return false;
  return static_cast<std::uintmax_t>(st.st_dev) == dev &&
         static_cast<std::uintmax_t>(st.st_ino) == ino;
}

bool stderr_is_journal() noexcept {
  return is_journal_stream(std::getenv("JOURNAL_STREAM"), 2);
}

}  // namespace akfilc::service
