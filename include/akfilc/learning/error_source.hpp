#pragma once
// Which output the learning law takes its error from: the measured y, or the state filter's
// estimate of it. A setting of both scenario files and the daemon.

namespace akfilc {

enum class ErrorSource { measured, filtered };

}  // namespace akfilc
