// A machine that stalls: on every CPU a SCHED_FIFO thread above the daemon's priorities spins
// for SPIN_MS, then sleeps for SLEEP_MS, so every other thread, the loop's included, gets only
// the gaps. For checking by hand that the in-process tests judge behaviour, not the machine's
// load (docs/testing.md, "Tests under load"):
//   akfilc_stall_load 100 50 60 &  ctest -L daemon
// Arguments: SPIN_MS SLEEP_MS [SECONDS (0: until killed)] [PRIORITY (50)]. Root or CAP_SYS_NICE.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <pthread.h>
#include <sched.h>
#include <string>
#include <thread>
#include <vector>

namespace {

void spin_and_sleep(int cpu, int priority, std::chrono::milliseconds spin,
                    std::chrono::milliseconds nap, std::chrono::steady_clock::time_point end) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  sched_param p{};
  p.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) {
    std::fprintf(stderr, "akfilc_stall_load: SCHED_FIFO %d refused (needs CAP_SYS_NICE)\n",
                 priority);
    std::exit(2);
  }
  using clock = std::chrono::steady_clock;
  while (clock::now() < end) {
    const auto until = clock::now() + spin;
    while (clock::now() < until) {
    }
    std::this_thread::sleep_for(nap);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: akfilc_stall_load SPIN_MS SLEEP_MS [SECONDS] [PRIORITY]\n");
    return 1;
  }
  const std::chrono::milliseconds spin{std::stoi(argv[1])}, nap{std::stoi(argv[2])};
  const int seconds = argc > 3 ? std::stoi(argv[3]) : 0;
  const int priority = argc > 4 ? std::stoi(argv[4]) : 50;
  const auto end = seconds > 0 ? std::chrono::steady_clock::now() + std::chrono::seconds(seconds)
                               : std::chrono::steady_clock::time_point::max();
  std::vector<std::thread> threads;
  const unsigned cpus = std::thread::hardware_concurrency();
  for (unsigned c = 0; c < (cpus == 0 ? 1 : cpus); ++c)
    threads.emplace_back(spin_and_sleep, static_cast<int>(c), priority, spin, nap, end);
  for (auto& t : threads) t.join();
  return 0;
}
