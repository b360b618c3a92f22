#pragma once
// Is stderr the journal? systemd connects a service's stderr to journald's stream socket and sets
// JOURNAL_STREAM=DEVICE:INODE of that socket (systemd.exec(5)). A line written there may start
// with a syslog priority, `<3>` (error) .. `<7>` (debug), which journald strips and stores as the
// entry's PRIORITY (sd-daemon(3), SD_ERR and friends); without one every line is info. The check
// compares the variable with stderr's own device and inode, as systemd.exec(5) advises: a child
// whose stderr was redirected elsewhere inherits the variable but must not print the prefixes.

namespace akfilc::service {

/// True when `journal_stream` (the JOURNAL_STREAM value, "DEVICE:INODE" in decimal) names the
/// file open on `fd`. Null, unparsable or another file: false.
bool is_journal_stream(const char* journal_stream, int fd) noexcept;

/// is_journal_stream(getenv("JOURNAL_STREAM"), 2).
bool stderr_is_journal() noexcept;

}  // namespace akfilc::service
