#include "signals.hpp"

#include <array>

namespace akfilc::apps::akfilcd {

namespace {

// Ends the process by default and means "stop" to whoever sends it: a terminal's ^C and ^\,
// systemd and kill(1), a dropped ssh session (SIGHUP), a UPS daemon (SIGPWR), the soft limit of
// RLIMIT_CPU or RLIMIT_RTTIME (SIGXCPU: the hard limit's SIGKILL follows, better stop now).
constexpr std::array kStop{SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGXCPU, SIGPWR};
// Ends the process by default but means nothing to akf-ilcd (it uses no timers, profilers or
// user signals): a stray one must not stop a machine mid-trial.
constexpr std::array kIgnoreLogged{SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGIO, SIGSTKFLT};

template <typename A>
bool in(const A& set, int sig) {
  for (const int s : set) {
    if (s == sig) return true;
  }
  return false;
}

}  // namespace

SignalAction signal_action(int sig) noexcept {
  if (in(kStop, sig)) return SignalAction::stop;
  if (in(kIgnoreLogged, sig)) return SignalAction::ignore;
  return SignalAction::none;
}

sigset_t take_signals() {
  struct sigaction ign {};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGPIPE, &ign, nullptr);
  sigaction(SIGXFSZ, &ign, nullptr);
  // Queued rather than merged: logging each could flood the log, so they are dropped unseen.
  for (int s = SIGRTMIN; s <= SIGRTMAX; ++s) sigaction(s, &ign, nullptr);
  sigset_t signals;
  sigemptyset(&signals);
  for (const int s : kStop) sigaddset(&signals, s);
  for (const int s : kIgnoreLogged) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

}  // namespace akfilc::apps::akfilcd
