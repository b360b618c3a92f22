// service::is_journal_stream: JOURNAL_STREAM matched against the file open on a descriptor.
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <akfilc/service/journal.hpp>

using akfilc::service::is_journal_stream;

namespace {

std::string stream_of(int fd) {
  struct stat st {};
  EXPECT_EQ(fstat(fd, &st), 0);
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
}

struct Pipe {
  int fd[2]{-1, -1};
  Pipe() { EXPECT_EQ(pipe(fd), 0); }
  ~Pipe() {
    close(fd[0]);
    close(fd[1]);
  }
};

}  // namespace

TEST(JournalStream, MatchesOnlyTheDescriptorsOwnDeviceAndInode) {
  Pipe a, b;
  const std::string sa = stream_of(a.fd[1]);
  EXPECT_TRUE(is_journal_stream(sa.c_str(), a.fd[1]));
  EXPECT_FALSE(is_journal_stream(sa.c_str(), b.fd[1])) << "another pipe";
  EXPECT_FALSE(is_journal_stream(stream_of(b.fd[1]).c_str(), a.fd[1]));
}

TEST(JournalStream, UnsetGarbageOrAClosedDescriptorIsNotTheJournal) {
  Pipe a;
  const std::string sa = stream_of(a.fd[1]);
  EXPECT_FALSE(is_journal_stream(nullptr, a.fd[1]));
  EXPECT_FALSE(is_journal_stream("", a.fd[1]));
  EXPECT_FALSE(is_journal_stream("journal", a.fd[1]));
  EXPECT_FALSE(is_journal_stream((sa + "x").c_str(), a.fd[1]));
  EXPECT_FALSE(is_journal_stream(sa.substr(0, sa.find(':')).c_str(), a.fd[1]));
  EXPECT_FALSE(is_journal_stream(sa.c_str(), -1));
}
