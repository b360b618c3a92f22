#pragma once
// Helpers that the format codec (state_format.cpp) and the file I/O (state_file.cpp) share.

#include <cstdint>
#include <string>

namespace akfilc::persistence::detail {

// v as "0x" and `digits` lower-case hex digits, zero-padded: how checksums and hashes are shown.
std::string hex(std::uint64_t v, int digits);

}  // namespace akfilc::persistence::detail
