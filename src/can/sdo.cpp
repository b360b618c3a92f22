#include <algorithm>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/sdo.hpp>

namespace akfilc::can::canopen {

namespace {

// Command specifiers (byte 0 bits 7..5) per direction.
constexpr std::uint8_t kCcsDownloadSegment = 0, kCcsDownload = 1, kCcsUpload = 2,
                       kCcsUploadSegment = 3, kCsAbort = 4, kCsBlockUpload = 5,
                       kCsBlockDownload = 6;
constexpr std::uint8_t kScsUploadSegment = 0, kScsDownloadSegment = 1, kScsUpload = 2,
                       kScsDownload = 3;

Sdo base(std::uint8_t node, SdoCommand c, std::uint16_t index, std::uint8_t sub) noexcept {
  Sdo s;
  s.node = node;
  s.command = c;
  s.to_server = c == SdoCommand::download_request || c == SdoCommand::upload_request ||
                c == SdoCommand::download_segment_request ||
                c == SdoCommand::upload_segment_request;
  s.index = index;
  s.subindex = sub;
  return s;
}

void copy_in(Sdo& s, const std::uint8_t* bytes, std::size_t n, std::size_t max) noexcept {
  s.length = static_cast<std::uint8_t>(std::min(n, max));
  for (std::size_t i = 0; i < s.length; ++i) s.data[i] = bytes[i];
}

Sdo expedited(std::uint8_t node, SdoCommand c, std::uint16_t index, std::uint8_t sub,
              const std::uint8_t* bytes, std::size_t n) noexcept {
  Sdo s = base(node, c, index, sub);
  s.expedited = true;
  s.size_indicated = true;
  copy_in(s, bytes, n, kSdoExpeditedMax);
  return s;
}

Sdo initiate(std::uint8_t node, SdoCommand c, std::uint16_t index, std::uint8_t sub,
             std::uint32_t size) noexcept {
  Sdo s = base(node, c, index, sub);
  s.size_indicated = true;
  s.size = size;
  return s;
}

void put_u32(Frame& f, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t get_u32(const Frame& f, std::size_t at) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(f.data[at + i]) << (8 * i);
  return v;
}

std::uint8_t command_specifier(SdoCommand c) noexcept {
  switch (c) {
    case SdoCommand::download_request:
      return kCcsDownload;
    case SdoCommand::download_response:
      return kScsDownload;
    case SdoCommand::download_segment_request:
      return kCcsDownloadSegment;
    case SdoCommand::download_segment_response:
      return kScsDownloadSegment;
    case SdoCommand::upload_request:
      return kCcsUpload;
    case SdoCommand::upload_response:
      return kScsUpload;
    case SdoCommand::upload_segment_request:
      return kCcsUploadSegment;
    case SdoCommand::upload_segment_response:
      return kScsUploadSegment;
    case SdoCommand::abort:
      return kCsAbort;
  }
  return kCsAbort;
}

void put_multiplexer(Frame& f, const Sdo& s) noexcept {
  f.data[1] = static_cast<std::uint8_t>(s.index & 0xFF);
  f.data[2] = static_cast<std::uint8_t>(s.index >> 8);
  f.data[3] = s.subindex;
}

// Initiate frames with data: n e s bits and the data or the size.
void put_initiate(Frame& f, const Sdo& s) noexcept {
  put_multiplexer(f, s);
  if (s.expedited) {
    f.data[0] |= 0x02;
    if (s.size_indicated) f.data[0] |= static_cast<std::uint8_t>(0x01 | ((4 - s.length) << 2));
    for (std::size_t i = 0; i < s.length && i < kSdoExpeditedMax; ++i) f.data[4 + i] = s.data[i];
  } else if (s.size_indicated) {
    f.data[0] |= 0x01;
    put_u32(f, 4, s.size);
  }
}

void put_segment(Frame& f, const Sdo& s) noexcept {
  const std::size_t n = std::min<std::size_t>(s.length, kSdoSegmentMax);
  f.data[0] |= static_cast<std::uint8_t>(((kSdoSegmentMax - n) << 1) | (s.last ? 1 : 0));
  for (std::size_t i = 0; i < n; ++i) f.data[1 + i] = s.data[i];
}

}  // namespace

Sdo sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept {
  return base(node, SdoCommand::upload_request, index, subindex);
}
Sdo sdo_download_expedited(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                           const std::uint8_t* bytes, std::size_t n) noexcept {
  return expedited(node, SdoCommand::download_request, index, subindex, bytes, n);
}
Sdo sdo_download_initiate(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                          std::uint32_t size) noexcept {
  return initiate(node, SdoCommand::download_request, index, subindex, size);
}
Sdo sdo_segment(std::uint8_t node, SdoCommand command, bool toggle, bool last,
                const std::uint8_t* bytes, std::size_t n) noexcept {
  Sdo s = base(node, command, 0, 0);
  s.toggle = toggle;
  s.last = last;
  copy_in(s, bytes, n, kSdoSegmentMax);
  return s;
}
Sdo sdo_toggle_only(std::uint8_t node, SdoCommand command, bool toggle) noexcept {
  Sdo s = base(node, command, 0, 0);
  s.toggle = toggle;
  return s;
}
Sdo sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept {
  return base(node, SdoCommand::download_response, index, subindex);
}
Sdo sdo_upload_expedited(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                         const std::uint8_t* bytes, std::size_t n) noexcept {
  return expedited(node, SdoCommand::upload_response, index, subindex, bytes, n);
}
Sdo sdo_upload_initiate(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                        std::uint32_t size) noexcept {
  return initiate(node, SdoCommand::upload_response, index, subindex, size);
}
Sdo sdo_abort(std::uint8_t node, bool to_server, std::uint16_t index, std::uint8_t subindex,
              std::uint32_t code) noexcept {
  Sdo s = base(node, SdoCommand::abort, index, subindex);
  s.to_server = to_server;
  s.abort_code = code;
  return s;
}

std::uint32_t sdo_value(const Sdo& s) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < s.length && i < 4; ++i)
    v |= static_cast<std::uint32_t>(s.data[i]) << (8 * i);
  return v;
}

Frame encode(const Sdo& s) noexcept {
  Frame f;
  f.id = (s.to_server ? kSdoRxBase : kSdoTxBase) + s.node;
  f.dlc = 8;  // CiA 301: an SDO frame always has 8 bytes, unused ones 0
  f.data[0] = static_cast<std::uint8_t>(command_specifier(s.command) << 5);
  switch (s.command) {
    case SdoCommand::download_request:
    case SdoCommand::upload_response:
      put_initiate(f, s);
      break;
    case SdoCommand::download_response:
    case SdoCommand::upload_request:
      put_multiplexer(f, s);
      break;
    case SdoCommand::download_segment_request:
    case SdoCommand::upload_segment_response:
      f.data[0] |= static_cast<std::uint8_t>(s.toggle ? 0x10 : 0);
      put_segment(f, s);
      break;
    case SdoCommand::download_segment_response:
    case SdoCommand::upload_segment_request:
      f.data[0] |= static_cast<std::uint8_t>(s.toggle ? 0x10 : 0);
      break;
    case SdoCommand::abort:
      put_multiplexer(f, s);
      put_u32(f, 4, s.abort_code);
      break;
  }
  return f;
}

namespace {

void get_multiplexer(Sdo& s, const Frame& f) noexcept {
  s.index = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
  s.subindex = f.data[3];
}

void get_initiate(Sdo& s, const Frame& f) noexcept {
  get_multiplexer(s, f);
  const std::uint8_t b = f.data[0];
  s.expedited = (b & 0x02) != 0;
  s.size_indicated = (b & 0x01) != 0;
  if (s.expedited) {
    s.length = s.size_indicated ? static_cast<std::uint8_t>(4 - ((b >> 2) & 0x03)) : 4;
    for (std::size_t i = 0; i < s.length; ++i) s.data[i] = f.data[4 + i];
  } else if (s.size_indicated) {
    s.size = get_u32(f, 4);
  }
}

// A segment's bytes; false when a segment that is not the last is short (n != 0).
bool get_segment(Sdo& s, const Frame& f) noexcept {
  const std::uint8_t b = f.data[0];
  s.toggle = (b & 0x10) != 0;
  s.last = (b & 0x01) != 0;
  s.length = static_cast<std::uint8_t>(kSdoSegmentMax - ((b >> 1) & 0x07));
  for (std::size_t i = 0; i < s.length; ++i) s.data[i] = f.data[1 + i];
  return s.last || s.length == kSdoSegmentMax;
}

// The command of a specifier on a channel; false for 5..7 (block transfers, unknown).
bool command_of(std::uint8_t cs, bool to_server, SdoCommand& out) noexcept {
  static constexpr SdoCommand kRequest[] = {
      SdoCommand::download_segment_request, SdoCommand::download_request,
      SdoCommand::upload_request, SdoCommand::upload_segment_request, SdoCommand::abort};
  static constexpr SdoCommand kResponse[] = {
      SdoCommand::upload_segment_response, SdoCommand::download_segment_response,
      SdoCommand::upload_response, SdoCommand::download_response, SdoCommand::abort};
  if (cs > kCsAbort) return false;
  out = to_server ? kRequest[cs] : kResponse[cs];
  return true;
}

}  // namespace

namespace detail {

DecodeResult decode_sdo(NodeId node, bool to_server, const Frame& f) noexcept {
  if (f.dlc != 8) return Reject::wrong_dlc;
  const std::uint8_t cs = f.data[0] >> 5;
  Sdo s;
  s.node = node.value();
  s.to_server = to_server;
  if (!command_of(cs, to_server, s.command)) {
    // 5 and 6 are block upload/download from the client; 5 from the server is block download
    // acknowledge, 6 block upload: all block transfer.
    const bool block = cs == kCsBlockUpload || cs == kCsBlockDownload;
    return block ? Reject::sdo_block_transfer : Reject::sdo_unknown_command;
  }
  switch (s.command) {
    case SdoCommand::download_request:
    case SdoCommand::upload_response:
      get_initiate(s, f);
      break;
    case SdoCommand::download_response:
    case SdoCommand::upload_request:
      get_multiplexer(s, f);
      break;
    case SdoCommand::download_segment_request:
    case SdoCommand::upload_segment_response:
      if (!get_segment(s, f)) return Reject::sdo_bad_segment;
      break;
    case SdoCommand::download_segment_response:
    case SdoCommand::upload_segment_request:
      s.toggle = (f.data[0] & 0x10) != 0;
      break;
    case SdoCommand::abort:
      get_multiplexer(s, f);
      s.abort_code = get_u32(f, 4);
      break;
  }
  return Message{s};
}

}  // namespace detail

std::string_view to_string(SdoCommand c) noexcept {
  switch (c) {
    case SdoCommand::download_request:
      return "initiate download request";
    case SdoCommand::download_response:
      return "initiate download response";
    case SdoCommand::download_segment_request:
      return "download segment request";
    case SdoCommand::download_segment_response:
      return "download segment response";
    case SdoCommand::upload_request:
      return "initiate upload request";
    case SdoCommand::upload_response:
      return "initiate upload response";
    case SdoCommand::upload_segment_request:
      return "upload segment request";
    case SdoCommand::upload_segment_response:
      return "upload segment response";
    case SdoCommand::abort:
      return "abort";
  }
  return "?";
}

}  // namespace akfilc::can::canopen
