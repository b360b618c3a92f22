#include <algorithm>

#include <akfilc/simulation/drive_sim_od.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace abort_code = can::canopen::sdo_abort_code;
using Kind = DriveFaults::Sdo::Kind;

SdoServer::SdoServer(unsigned node, std::vector<DriveFaults::Sdo> faults)
    : node_(static_cast<std::uint8_t>(node)) {
  for (const auto& f : faults) {
    if (f.node == 0 || f.node == node) faults_.push_back(f);
  }
}

const DriveFaults::Sdo* SdoServer::fault_for(std::uint16_t index, std::uint8_t sub) const noexcept {
  for (const auto& f : faults_) {
    if (f.index == index && f.subindex == sub) return &f;
  }
  return nullptr;
}

can::Frame SdoServer::abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code) {
  transfer_ = Transfer::none;
  return co::encode(co::sdo_abort(node_, false, index, sub, code));
}

std::optional<can::Frame> SdoServer::on_request(const co::Sdo& r, ObjectDictionary& od,
                                                std::uint32_t& written) {
  written = 0;
  if (!r.to_server || r.node != node_) return std::nullopt;
  switch (r.command) {
    case co::SdoCommand::upload_request:
    case co::SdoCommand::download_request: {
      const DriveFaults::Sdo* f = fault_for(r.index, r.subindex);
      if (f != nullptr && f->kind == Kind::no_answer) return std::nullopt;
      if (f != nullptr && f->kind == Kind::abort) return abort(r.index, r.subindex, f->value);
      if (r.command == co::SdoCommand::upload_request) return initiate_upload(r, od);
      return initiate_download(r, od, written);
    }
    case co::SdoCommand::upload_segment_request:
      return upload_segment(r);
    case co::SdoCommand::download_segment_request:
      return download_segment(r, od, written);
    case co::SdoCommand::abort:
      transfer_ = Transfer::none;  // the client gave up
      return std::nullopt;
    default:
      return abort(r.index, r.subindex, abort_code::kCommandSpecifier);
  }
}

std::optional<can::Frame> SdoServer::initiate_upload(const co::Sdo& r, const ObjectDictionary& od) {
  std::vector<std::uint8_t> bytes;
  if (const std::uint32_t code = od.read(r.index, r.subindex, bytes); code != 0)
    return abort(r.index, r.subindex, code);
  const DriveFaults::Sdo* f = fault_for(r.index, r.subindex);
  if (f != nullptr && f->kind == Kind::wrong_value) {
    for (std::size_t i = 0; i < bytes.size(); ++i)
      bytes[i] = static_cast<std::uint8_t>(f->value >> (8 * std::min<std::size_t>(i, 3)));
  }
  if (!bytes.empty() && bytes.size() <= co::kSdoExpeditedMax) {
    return co::encode(
        co::sdo_upload_expedited(node_, r.index, r.subindex, bytes.data(), bytes.size()));
  }
  transfer_ = Transfer::upload;
  index_ = r.index;
  subindex_ = r.subindex;
  buffer_ = std::move(bytes);
  at_ = 0;
  toggle_ = false;
  return co::encode(co::sdo_upload_initiate(node_, r.index, r.subindex,
                                            static_cast<std::uint32_t>(buffer_.size())));
}

std::optional<can::Frame> SdoServer::upload_segment(const co::Sdo& r) {
  if (transfer_ != Transfer::upload) return abort(0, 0, abort_code::kCommandSpecifier);
  if (r.toggle != toggle_) return abort(index_, subindex_, abort_code::kToggleBit);
  const std::size_t n = std::min(co::kSdoSegmentMax, buffer_.size() - at_);
  const bool last = at_ + n == buffer_.size();
  const can::Frame f = co::encode(co::sdo_segment(node_, co::SdoCommand::upload_segment_response,
                                                  toggle_, last, buffer_.data() + at_, n));
  at_ += n;
  toggle_ = !toggle_;
  if (last) transfer_ = Transfer::none;
  return f;
}

std::optional<can::Frame> SdoServer::initiate_download(const co::Sdo& r, ObjectDictionary& od,
                                                       std::uint32_t& written) {
  if (r.expedited) {
    if (const std::uint32_t code = od.write(r.index, r.subindex, r.data.data(), r.length);
        code != 0)
      return abort(r.index, r.subindex, code);
    written = (static_cast<std::uint32_t>(r.index) << 8) | r.subindex;
    return co::encode(co::sdo_download_response(node_, r.index, r.subindex));
  }
  // Segmented: the object must exist and be writable before any segment is taken.
  const OdEntry* e = od.find(r.index, r.subindex);
  if (e == nullptr) {
    std::vector<std::uint8_t> ignored;
    return abort(r.index, r.subindex, od.read(r.index, r.subindex, ignored));
  }
  if (e->access == OdAccess::ro || e->access == OdAccess::constant)
    return abort(r.index, r.subindex, abort_code::kReadOnly);
  transfer_ = Transfer::download;
  index_ = r.index;
  subindex_ = r.subindex;
  buffer_.clear();
  size_ = r.size_indicated ? r.size : 0;
  toggle_ = false;
  return co::encode(co::sdo_download_response(node_, r.index, r.subindex));
}

std::optional<can::Frame> SdoServer::download_segment(const co::Sdo& r, ObjectDictionary& od,
                                                      std::uint32_t& written) {
  if (transfer_ != Transfer::download) return abort(0, 0, abort_code::kCommandSpecifier);
  if (r.toggle != toggle_) return abort(index_, subindex_, abort_code::kToggleBit);
  buffer_.insert(buffer_.end(), r.data.begin(), r.data.begin() + r.length);
  if (buffer_.size() > 255) return abort(index_, subindex_, abort_code::kOutOfMemory);
  const can::Frame ack =
      co::encode(co::sdo_toggle_only(node_, co::SdoCommand::download_segment_response, toggle_));
  toggle_ = !toggle_;
  if (!r.last) return ack;
  transfer_ = Transfer::none;
  if (size_ != 0 && buffer_.size() != size_)
    return abort(index_, subindex_, abort_code::kLengthMismatch);
  if (const std::uint32_t code = od.write(index_, subindex_, buffer_.data(), buffer_.size());
      code != 0)
    return abort(index_, subindex_, code);
  written = (static_cast<std::uint32_t>(index_) << 8) | subindex_;
  return ack;
}

}  // namespace akfilc::drive
