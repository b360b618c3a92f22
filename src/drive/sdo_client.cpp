#include <algorithm>

#include <akfilc/drive/sdo_client.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace abort_code = can::canopen::sdo_abort_code;

std::string_view to_string(SdoError e) noexcept {
  switch (e) {
    case SdoError::none:
      return "none";
    case SdoError::timeout:
      return "no answer";
    case SdoError::aborted:
      return "aborted by the drive";
    case SdoError::protocol:
      return "protocol error";
  }
  return "?";
}

can::Frame SdoClient::initiate_frame() const noexcept {
  if (upload_) return co::encode(co::sdo_upload_request(node_, index_, subindex_));
  if (size_ <= co::kSdoExpeditedMax)
    return co::encode(co::sdo_download_expedited(node_, index_, subindex_, data_.data(), size_));
  return co::encode(
      co::sdo_download_initiate(node_, index_, subindex_, static_cast<std::uint32_t>(size_)));
}

void SdoClient::begin(std::uint16_t index, std::uint8_t subindex, bool upload) noexcept {
  status_ = Status::busy;
  error_ = SdoError::none;
  abort_code_ = 0;
  upload_ = upload;
  index_ = index;
  subindex_ = subindex;
  attempts_ = 1;
  step_ = Step::initiate;
}

can::Frame SdoClient::upload(std::uint16_t index, std::uint8_t subindex, double now) noexcept {
  begin(index, subindex, true);
  size_ = expected_ = 0;
  return sent(initiate_frame(), now);
}

can::Frame SdoClient::download(std::uint16_t index, std::uint8_t subindex, const std::uint8_t* data,
                               std::size_t n, double now) noexcept {
  begin(index, subindex, false);
  size_ = std::clamp<std::size_t>(n, 1, kMaxData);
  std::copy_n(data, std::min(n, kMaxData), data_.begin());
  sent_ = 0;
  return sent(initiate_frame(), now);
}

can::Frame SdoClient::download_value(std::uint16_t index, std::uint8_t subindex,
                                     std::uint32_t value, std::size_t n, double now) noexcept {
  std::array<std::uint8_t, 4> b{};
  for (std::size_t i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(value >> (8 * i));
  return download(index, subindex, b.data(), std::clamp<std::size_t>(n, 1, 4), now);
}

std::uint32_t SdoClient::value() const noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size_ && i < 4; ++i)
    v |= static_cast<std::uint32_t>(data_[i]) << (8 * i);
  return v;
}

can::Frame SdoClient::fail(SdoError e, std::uint32_t code) noexcept {
  status_ = Status::failed;
  error_ = e;
  abort_code_ = code;
  return co::encode(co::sdo_abort(node_, true, index_, subindex_, code));
}

std::optional<can::Frame> SdoClient::on_time(double now) noexcept {
  if (status_ != Status::busy || now < deadline_) return std::nullopt;
  if (attempts_ > timing_.retries) return fail(SdoError::timeout, abort_code::kTimeout);
  ++attempts_;
  // The whole transfer again: the server has forgotten a segmented one it timed out itself.
  step_ = Step::initiate;
  toggle_ = false;
  sent_ = 0;
  if (upload_) size_ = expected_ = 0;
  return sent(initiate_frame(), now);
}

std::optional<can::Frame> SdoClient::on_response(const co::Sdo& s, double now) noexcept {
  if (status_ != Status::busy || s.node != node_ || s.to_server) {
    ++ignored_;
    return std::nullopt;
  }
  if (s.command == co::SdoCommand::abort) {
    // An abort naming another object answers an earlier transfer.
    if (!names_this_object(s)) {
      ++ignored_;
      return std::nullopt;
    }
    status_ = Status::failed;
    error_ = SdoError::aborted;
    abort_code_ = s.abort_code;
    return std::nullopt;
  }
  return upload_ ? on_upload(s, now) : on_download(s, now);
}

std::optional<can::Frame> SdoClient::on_upload(const co::Sdo& s, double now) noexcept {
  if (step_ == Step::segment) return take_segment(s, now);
  // A write's confirmation, or a read of another object, answers an earlier transfer.
  if (s.command == co::SdoCommand::download_response ||
      (s.command == co::SdoCommand::upload_response && !names_this_object(s))) {
    ++ignored_;
    return std::nullopt;
  }
  if (s.command != co::SdoCommand::upload_response)
    return fail(SdoError::protocol, abort_code::kCommandSpecifier);
  if (s.expedited) {
    size_ = s.length;
    std::copy_n(s.data.begin(), s.length, data_.begin());
    status_ = Status::done;
    return std::nullopt;
  }
  if (s.size_indicated && s.size > kMaxData)
    return fail(SdoError::protocol, abort_code::kOutOfMemory);
  expected_ = s.size_indicated ? s.size : 0;
  step_ = Step::segment;
  toggle_ = false;
  return sent(co::encode(co::sdo_toggle_only(node_, co::SdoCommand::upload_segment_request, false)),
              now);
}

std::optional<can::Frame> SdoClient::take_segment(const co::Sdo& s, double now) noexcept {
  if (s.command != co::SdoCommand::upload_segment_response)
    return fail(SdoError::protocol, abort_code::kCommandSpecifier);
  if (s.toggle != toggle_) return fail(SdoError::protocol, abort_code::kToggleBit);
  if (size_ + s.length > kMaxData) return fail(SdoError::protocol, abort_code::kOutOfMemory);
  std::copy_n(s.data.begin(), s.length, data_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += s.length;
  if (s.last) {
    // The size the server announced is what it must have sent.
    if (expected_ != 0 && size_ != expected_)
      return fail(SdoError::protocol, abort_code::kLengthMismatch);
    status_ = Status::done;
    return std::nullopt;
  }
  toggle_ = !toggle_;
  return sent(
      co::encode(co::sdo_toggle_only(node_, co::SdoCommand::upload_segment_request, toggle_)), now);
}

can::Frame SdoClient::next_download_segment() noexcept {
  const std::size_t n = std::min(co::kSdoSegmentMax, size_ - sent_);
  const bool last = sent_ + n == size_;
  const can::Frame f = co::encode(co::sdo_segment(node_, co::SdoCommand::download_segment_request,
                                                  toggle_, last, data_.data() + sent_, n));
  sent_ += n;
  return f;
}

std::optional<can::Frame> SdoClient::on_download(const co::Sdo& s, double now) noexcept {
  if (step_ == Step::initiate) {
    if (s.command == co::SdoCommand::upload_response ||
        (s.command == co::SdoCommand::download_response && !names_this_object(s))) {
      ++ignored_;  // answers an earlier transfer
      return std::nullopt;
    }
    if (s.command != co::SdoCommand::download_response)
      return fail(SdoError::protocol, abort_code::kCommandSpecifier);
    if (size_ <= co::kSdoExpeditedMax) {
      status_ = Status::done;
      return std::nullopt;
    }
    step_ = Step::segment;
    toggle_ = false;
    return sent(next_download_segment(), now);
  }
  if (s.command != co::SdoCommand::download_segment_response)
    return fail(SdoError::protocol, abort_code::kCommandSpecifier);
  if (s.toggle != toggle_) return fail(SdoError::protocol, abort_code::kToggleBit);
  if (sent_ == size_) {
    status_ = Status::done;
    return std::nullopt;
  }
  toggle_ = !toggle_;
  return sent(next_download_segment(), now);
}

}  // namespace akfilc::drive
