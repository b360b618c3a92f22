// The SDO codec (CiA 301): golden frames, round trips of every command, malformed frames
// rejected with their reason, and the abort codes named.

#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/can/canopen.hpp>

namespace akfilc::can::canopen {
namespace {

const std::uint8_t kFour[] = {0x78, 0x56, 0x34, 0x12};
const std::uint8_t kSeven[] = {'a', 'k', 'f', '-', 'i', 'l', 'c'};

TEST(Sdo, GoldenFrames) {
  // Read 0x1018:01 from node 5; the drive answers 4 bytes expedited (0x43).
  EXPECT_EQ(encode(sdo_upload_request(5, 0x1018, 0x01)),
            Frame::standard(0x605, {0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_upload_expedited(5, 0x1018, 0x01, kFour, 4)),
            Frame::standard(0x585, {0x43, 0x18, 0x10, 0x01, 0x78, 0x56, 0x34, 0x12}));
  // Write one byte to 0x6060 (0x2F: n = 3), two to 0x1017 (0x2B), four (0x23).
  const std::uint8_t mode[] = {0xFF};
  EXPECT_EQ(encode(sdo_download_expedited(1, 0x6060, 0, mode, 1)),
            Frame::standard(0x601, {0x2F, 0x60, 0x60, 0x00, 0xFF, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_download_expedited(1, 0x1017, 0, kFour, 2)),
            Frame::standard(0x601, {0x2B, 0x17, 0x10, 0x00, 0x78, 0x56, 0, 0}));
  EXPECT_EQ(encode(sdo_download_expedited(1, 0x1006, 0, kFour, 4)),
            Frame::standard(0x601, {0x23, 0x06, 0x10, 0x00, 0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(encode(sdo_download_response(1, 0x1006, 0)),
            Frame::standard(0x581, {0x60, 0x06, 0x10, 0x00, 0, 0, 0, 0}));
  // Segmented: initiate with a size (0x21 / 0x41), segments 0x00 / 0x10 toggles, last with n.
  EXPECT_EQ(encode(sdo_download_initiate(2, 0x2100, 0, 9)),
            Frame::standard(0x602, {0x21, 0x00, 0x21, 0x00, 9, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_upload_initiate(2, 0x1008, 0, 23)),
            Frame::standard(0x582, {0x41, 0x08, 0x10, 0x00, 23, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_segment(2, SdoCommand::download_segment_request, false, false, kSeven, 7)),
            Frame::standard(0x602, {0x00, 'a', 'k', 'f', '-', 'i', 'l', 'c'}));
  EXPECT_EQ(encode(sdo_segment(2, SdoCommand::upload_segment_response, true, true, kSeven, 2)),
            Frame::standard(0x582, {0x1B, 'a', 'k', 0, 0, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_toggle_only(2, SdoCommand::upload_segment_request, true)),
            Frame::standard(0x602, {0x70, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(encode(sdo_toggle_only(2, SdoCommand::download_segment_response, true)),
            Frame::standard(0x582, {0x30, 0, 0, 0, 0, 0, 0, 0}));
  // Abort 0x06020000 (object does not exist) from the drive.
  EXPECT_EQ(encode(sdo_abort(3, false, 0x60C2, 1, sdo_abort_code::kNoObject)),
            Frame::standard(0x583, {0x80, 0xC2, 0x60, 0x01, 0x00, 0x00, 0x02, 0x06}));
}

std::vector<Sdo> every_kind_of_sdo() {
  std::vector<Sdo> v;
  for (std::uint8_t node : {std::uint8_t{1}, std::uint8_t{127}}) {
    v.push_back(sdo_upload_request(node, 0x1A00, 3));
    v.push_back(sdo_download_initiate(node, 0x2100, 0, 20));
    v.push_back(sdo_upload_initiate(node, 0x1008, 0, 40));
    v.push_back(sdo_download_response(node, 0x1400, 1));
    for (std::size_t n = 1; n <= 4; ++n) {
      v.push_back(sdo_download_expedited(node, 0x6060, 0, kFour, n));
      v.push_back(sdo_upload_expedited(node, 0x6061, 0, kFour, n));
    }
    for (bool toggle : {false, true}) {
      for (std::size_t n = 0; n <= 7; ++n) {
        v.push_back(
            sdo_segment(node, SdoCommand::download_segment_request, toggle, true, kSeven, n));
        v.push_back(
            sdo_segment(node, SdoCommand::upload_segment_response, toggle, true, kSeven, n));
      }
      v.push_back(sdo_segment(node, SdoCommand::upload_segment_response, toggle, false, kSeven, 7));
      v.push_back(sdo_toggle_only(node, SdoCommand::upload_segment_request, toggle));
      v.push_back(sdo_toggle_only(node, SdoCommand::download_segment_response, toggle));
    }
    for (bool to_server : {false, true})
      v.push_back(sdo_abort(node, to_server, 0x1017, 0, sdo_abort_code::kReadOnly));
  }
  return v;
}

TEST(Sdo, EveryCommandRoundTrips) {
  for (const Sdo& s : every_kind_of_sdo()) {
    const Frame f = encode(s);
    ASSERT_TRUE(f.valid());
    const DecodeResult r = decode(f);
    ASSERT_TRUE(r.ok()) << to_string(f) << ": " << to_string(r.reason());
    ASSERT_NE(r.get<Sdo>(), nullptr) << to_string(f);
    EXPECT_EQ(*r.get<Sdo>(), s) << to_string(f) << " (" << to_string(s.command) << ")";
    EXPECT_EQ(encode(r.message()), f);
  }
}

TEST(Sdo, ExpeditedWithoutSizeCarriesFourBytes) {
  // e = 1, s = 0: the size is not indicated, all four data bytes count.
  const DecodeResult r = decode(Frame::standard(0x581, {0x42, 0x00, 0x10, 0x00, 1, 2, 3, 4}));
  ASSERT_NE(r.get<Sdo>(), nullptr);
  EXPECT_EQ(r.get<Sdo>()->length, 4);
  EXPECT_EQ(sdo_value(*r.get<Sdo>()), 0x04030201U);
}

TEST(Sdo, MalformedFramesAreRejectedWithTheirReason) {
  const std::vector<std::pair<Frame, Reject>> cases = {
      {Frame::standard(0x581, {0x43, 0x18, 0x10, 0x01}), Reject::wrong_dlc},
      {Frame::standard(0x601), Reject::wrong_dlc},
      {Frame::standard(0x580, {0x40, 0, 0, 0, 0, 0, 0, 0}), Reject::invalid_node_id},
      {Frame::standard(0x600, {0x40, 0, 0, 0, 0, 0, 0, 0}), Reject::invalid_node_id},
      {Frame::standard(0x601, {0xE0, 0, 0, 0, 0, 0, 0, 0}), Reject::sdo_unknown_command},
      {Frame::standard(0x581, {0xE0, 0, 0, 0, 0, 0, 0, 0}), Reject::sdo_unknown_command},
      {Frame::standard(0x601, {0xA0, 0, 0x10, 0, 0, 0, 0, 0}), Reject::sdo_block_transfer},
      {Frame::standard(0x601, {0xC2, 0, 0x10, 0, 0, 0, 0, 0}), Reject::sdo_block_transfer},
      {Frame::standard(0x581, {0xA2, 0, 0, 0, 0, 0, 0, 0}), Reject::sdo_block_transfer},
      // A download segment that is not the last (c = 0) but says n = 3 unused bytes.
      {Frame::standard(0x601, {0x06, 1, 2, 3, 4, 0, 0, 0}), Reject::sdo_bad_segment},
      {Frame::standard(0x581, {0x1E, 0, 0, 0, 0, 0, 0, 0}), Reject::sdo_bad_segment},
  };
  for (const auto& [f, why] : cases) {
    const DecodeResult r = decode(f);
    ASSERT_FALSE(r.ok()) << to_string(f);
    EXPECT_EQ(r.reason(), why) << to_string(f) << ": " << to_string(r.reason());
    EXPECT_FALSE(to_string(r.reason()).empty());
  }
  EXPECT_EQ(to_string(Reject::sdo_block_transfer), "SDO block transfer (not supported)");
}

TEST(Sdo, EveryAbortCodeHasItsName) {
  std::set<std::string> names;
  for (std::uint32_t code : kSdoAbortCodes) {
    const std::string_view name = sdo_abort_name(code);
    EXPECT_NE(name, "unknown abort code") << std::hex << code;
    names.insert(std::string(name));
    // It survives the wire.
    const DecodeResult r = decode(encode(sdo_abort(9, false, 0x1000, 0, code)));
    ASSERT_NE(r.get<Sdo>(), nullptr);
    EXPECT_EQ(r.get<Sdo>()->abort_code, code);
  }
  EXPECT_EQ(names.size(), kSdoAbortCodes.size()) << "two codes share a name";
  EXPECT_EQ(sdo_abort_name(0x06020000), "object does not exist in the object dictionary");
  EXPECT_EQ(sdo_abort_name(0x06010002), "attempt to write a read only object");
  EXPECT_EQ(sdo_abort_name(0x06070010),
            "data type does not match, length of service parameter does not match");
  EXPECT_EQ(sdo_abort_name(0x06090031), "value of parameter written too high");
  EXPECT_EQ(sdo_abort_name(0x12345678), "unknown abort code");
}

}  // namespace
}  // namespace akfilc::can::canopen
