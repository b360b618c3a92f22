// realtime.cpu keeps the daemon's other threads off the loop's CPU (runtime::keep_off_cpu, called
// by akf-ilcd's main thread before it starts any): the caller and every thread it starts after
// lose that CPU; where it is the only one allowed, or no CPU is named, nothing changes.
#include <pthread.h>
#include <sched.h>
#include <thread>

#include <gtest/gtest.h>

#include <akfilc/runtime/realtime.hpp>

namespace {

cpu_set_t affinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  pthread_getaffinity_np(pthread_self(), sizeof(set), &set);
  return set;
}

}  // namespace

TEST(RealtimeCpu, TheCallerAndTheThreadsItStartsLeaveTheLoopsCpu) {
  const cpu_set_t all = affinity();
  if (CPU_COUNT(&all) < 2) GTEST_SKIP() << "one CPU allowed: nothing to keep apart";
  int loop_cpu = 0;
  while (!CPU_ISSET(loop_cpu, &all)) ++loop_cpu;
  bool kept = false, caller_off = false, child_off = false;
  int others = 0;
  std::thread([&] {  // not the test's own thread: its affinity stays as it was
    kept = akfilc::runtime::keep_off_cpu(loop_cpu);
    const cpu_set_t mine = affinity();
    caller_off = !CPU_ISSET(loop_cpu, &mine);
    others = CPU_COUNT(&mine);
    std::thread([&] {
      const cpu_set_t child = affinity();
      child_off = !CPU_ISSET(loop_cpu, &child);
    }).join();
  })
      .join();
  EXPECT_TRUE(kept);
  EXPECT_TRUE(caller_off);
  EXPECT_EQ(others, CPU_COUNT(&all) - 1) << "every other CPU stays allowed";
  EXPECT_TRUE(child_off) << "a thread started after inherits it";
  const cpu_set_t own = affinity();
  EXPECT_TRUE(CPU_ISSET(loop_cpu, &own)) << "the test's thread was not touched";
}

TEST(RealtimeCpu, NoCpuOrTheOnlyOneChangesNothing) {
  const cpu_set_t all = affinity();
  int cpu = 0;
  while (!CPU_ISSET(cpu, &all)) ++cpu;
  bool none = true, only = true, still = false;
  std::thread([&] {
    none = akfilc::runtime::keep_off_cpu(-1);
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    only = akfilc::runtime::keep_off_cpu(cpu);
    const cpu_set_t after = affinity();
    still = CPU_ISSET(cpu, &after) && CPU_COUNT(&after) == 1;
  }).join();
  EXPECT_FALSE(none);
  EXPECT_FALSE(only) << "a thread must keep at least one CPU";
  EXPECT_TRUE(still);
}
