#pragma once
// What akf-ilcd does with each signal whose default action would end it (docs/operations.md,
// "Signals"). A stop signal stops the run as SIGTERM does: the sample in progress completes, the
// drives are quick-stopped and disabled, the learned state is persisted, the summary printed.
// Ignored ones are logged and change nothing. The signals a fault raises in the faulting thread
// itself (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGSYS) keep their default: the
// process cannot go on safely; the drives stop on the missing SYNC and heartbeat, and systemd
// restarts the service from the persisted state.

#include <signal.h>

namespace akfilc::apps::akfilcd {

enum class SignalAction { stop, ignore, none };

/// The action for `sig` (none: a signal the daemon does not take, e.g. 0 from a timeout).
SignalAction signal_action(int sig) noexcept;

/// Sets SIG_IGN where a signal is raised by a failing call in the calling thread (SIGPIPE: the
/// call returns EPIPE; SIGXFSZ: EFBIG, reported as a failed state write) and for the real-time
/// signals; blocks the stop and the logged-ignored signals in every thread (each inherits the
/// mask) and returns them, for the main thread's sigtimedwait.
sigset_t take_signals();

}  // namespace akfilc::apps::akfilcd
