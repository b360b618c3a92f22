// The SDO client's state machine, frame by frame: the frames it sends are compared with what
// CiA 301 prescribes, the server's side is played by hand.

#include <optional>
#include <string>

#include <gtest/gtest.h>

#include <akfilc/can/canopen.hpp>
#include <akfilc/drive/sdo_client.hpp>

namespace akfilc::drive {
namespace {

namespace co = can::canopen;
using Status = SdoClient::Status;

co::Sdo as_sdo(const can::Frame& f) {
  const co::DecodeResult r = co::decode(f);
  EXPECT_TRUE(r.ok()) << can::to_string(f);
  const co::Sdo* s = r.get<co::Sdo>();
  EXPECT_NE(s, nullptr) << can::to_string(f);
  return s ? *s : co::Sdo{};
}

TEST(SdoClient, ExpeditedUploadAndDownload) {
  SdoClient c(4, SdoTiming{0.1, 2});
  EXPECT_EQ(c.upload(0x1018, 1, 0.0),
            can::Frame::standard(0x604, {0x40, 0x18, 0x10, 1, 0, 0, 0, 0}));
  EXPECT_EQ(c.status(), Status::busy);
  const std::uint8_t vendor[] = {0x9A, 0x02, 0x00, 0x00};
  EXPECT_FALSE(c.on_response(co::sdo_upload_expedited(4, 0x1018, 1, vendor, 4), 0.01));
  ASSERT_EQ(c.status(), Status::done);
  EXPECT_EQ(c.value(), 0x029AU);
  EXPECT_EQ(c.size(), 4U);

  EXPECT_EQ(c.download_value(0x6060, 0, 0xFF, 1, 0.02),
            can::Frame::standard(0x604, {0x2F, 0x60, 0x60, 0, 0xFF, 0, 0, 0}));
  EXPECT_FALSE(c.on_response(co::sdo_download_response(4, 0x6060, 0), 0.03));
  EXPECT_EQ(c.status(), Status::done);
  EXPECT_EQ(c.error(), SdoError::none);
}

TEST(SdoClient, SegmentedUploadCollectsEverySegment) {
  const std::string name = "akf-ilc simulated drive";  // 23 bytes: 4 segments
  SdoClient c(2, SdoTiming{});
  (void)c.upload(0x1008, 0, 0.0);
  auto next = c.on_response(co::sdo_upload_initiate(2, 0x1008, 0, 23), 0.0);
  bool toggle = false;
  for (std::size_t at = 0; at < name.size(); at += 7) {
    ASSERT_TRUE(next.has_value());
    EXPECT_EQ(*next,
              co::encode(co::sdo_toggle_only(2, co::SdoCommand::upload_segment_request, toggle)));
    const std::size_t n = std::min<std::size_t>(7, name.size() - at);
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(name.data() + at);
    next = c.on_response(co::sdo_segment(2, co::SdoCommand::upload_segment_response, toggle,
                                         at + n == name.size(), bytes, n),
                         0.0);
    toggle = !toggle;
  }
  EXPECT_FALSE(next.has_value());
  ASSERT_EQ(c.status(), Status::done);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(c.data()), c.size()), name);
}

TEST(SdoClient, SegmentedDownloadSendsSegmentsWithToggles) {
  const std::string label = "gantry X axis";  // 13 bytes: 7 + 6
  SdoClient c(3, SdoTiming{});
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(label.data());
  EXPECT_EQ(c.download(0x2100, 0, bytes, label.size(), 0.0),
            co::encode(co::sdo_download_initiate(3, 0x2100, 0, 13)));
  auto seg = c.on_response(co::sdo_download_response(3, 0x2100, 0), 0.0);
  ASSERT_TRUE(seg);
  EXPECT_EQ(as_sdo(*seg),
            co::sdo_segment(3, co::SdoCommand::download_segment_request, false, false, bytes, 7));
  seg = c.on_response(co::sdo_toggle_only(3, co::SdoCommand::download_segment_response, false), 0);
  ASSERT_TRUE(seg);
  EXPECT_EQ(as_sdo(*seg),
            co::sdo_segment(3, co::SdoCommand::download_segment_request, true, true, bytes + 7, 6));
  EXPECT_FALSE(
      c.on_response(co::sdo_toggle_only(3, co::SdoCommand::download_segment_response, true), 0));
  EXPECT_EQ(c.status(), Status::done);
}

TEST(SdoClient, TimeoutRetriesABoundedNumberOfTimesThenAborts) {
  SdoClient c(1, SdoTiming{0.1, 2});
  const can::Frame request = c.upload(0x1017, 0, 10.0);
  EXPECT_FALSE(c.on_time(10.09)) << "not yet timed out";
  // Two retries, each the same request again, each with a fresh timeout.
  auto r = c.on_time(10.1);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, request);
  EXPECT_EQ(c.attempts(), 2);
  EXPECT_FALSE(c.on_time(10.15));
  r = c.on_time(10.2);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, request);
  EXPECT_EQ(c.attempts(), 3);
  EXPECT_EQ(c.status(), Status::busy);
  // The third attempt times out: the client gives up and tells the server so.
  r = c.on_time(10.3);
  ASSERT_TRUE(r);
  EXPECT_EQ(as_sdo(*r), co::sdo_abort(1, true, 0x1017, 0, co::sdo_abort_code::kTimeout));
  EXPECT_EQ(c.status(), Status::failed);
  EXPECT_EQ(c.error(), SdoError::timeout);
  EXPECT_EQ(c.abort_code(), 0x05040000U);
  EXPECT_FALSE(c.on_time(11.0)) << "nothing more once failed";
}

TEST(SdoClient, AnswerToARetrySucceeds) {
  SdoClient c(1, SdoTiming{0.1, 1});
  (void)c.download_value(0x1017, 0, 100, 2, 0.0);
  ASSERT_TRUE(c.on_time(0.1));  // the retry
  EXPECT_FALSE(c.on_response(co::sdo_download_response(1, 0x1017, 0), 0.15));
  EXPECT_EQ(c.status(), Status::done);
  EXPECT_EQ(c.attempts(), 2);
}

TEST(SdoClient, ServerAbortFailsWithItsCode) {
  SdoClient c(6, SdoTiming{});
  (void)c.download_value(0x1018, 1, 7, 4, 0.0);
  EXPECT_FALSE(c.on_response(co::sdo_abort(6, false, 0x1018, 1, co::sdo_abort_code::kReadOnly), 0));
  EXPECT_EQ(c.status(), Status::failed);
  EXPECT_EQ(c.error(), SdoError::aborted);
  EXPECT_EQ(co::sdo_abort_name(c.abort_code()), "attempt to write a read only object");
}

TEST(SdoClient, StaleAnswersAreIgnored) {
  SdoClient c(1, SdoTiming{});
  (void)c.upload(0x1400, 1, 0.0);
  // The write before it, confirmed late; a read of another object; another node; an abort of an
  // earlier transfer.
  EXPECT_FALSE(c.on_response(co::sdo_download_response(1, 0x1400, 1), 0));
  const std::uint8_t b[] = {1, 2, 3, 4};
  EXPECT_FALSE(c.on_response(co::sdo_upload_expedited(1, 0x1400, 2, b, 1), 0));
  EXPECT_FALSE(c.on_response(co::sdo_upload_expedited(2, 0x1400, 1, b, 4), 0));
  EXPECT_FALSE(c.on_response(co::sdo_abort(1, false, 0x1600, 0, co::sdo_abort_code::kGeneral), 0));
  EXPECT_EQ(c.status(), Status::busy);
  EXPECT_EQ(c.ignored(), 4U);
  EXPECT_FALSE(c.on_response(co::sdo_upload_expedited(1, 0x1400, 1, b, 4), 0));
  EXPECT_EQ(c.status(), Status::done);
  EXPECT_EQ(c.value(), 0x04030201U);
}

TEST(SdoClient, ProtocolViolationsAbortWithTheirCode) {
  // A segment answering an initiate; a toggle bit that did not alternate; more than fits.
  SdoClient c(1, SdoTiming{});
  (void)c.upload(0x1008, 0, 0.0);
  auto r =
      c.on_response(co::sdo_toggle_only(1, co::SdoCommand::download_segment_response, false), 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(as_sdo(*r).abort_code, co::sdo_abort_code::kCommandSpecifier);
  EXPECT_EQ(c.error(), SdoError::protocol);

  (void)c.upload(0x1008, 0, 0.0);
  ASSERT_TRUE(c.on_response(co::sdo_upload_initiate(1, 0x1008, 0, 14), 0));
  const std::uint8_t seg[7] = {};
  r = c.on_response(
      co::sdo_segment(1, co::SdoCommand::upload_segment_response, true, false, seg, 7), 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(as_sdo(*r).abort_code, co::sdo_abort_code::kToggleBit);

  (void)c.upload(0x1008, 0, 0.0);
  r = c.on_response(co::sdo_upload_initiate(1, 0x1008, 0, 1000), 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(as_sdo(*r).abort_code, co::sdo_abort_code::kOutOfMemory);
  EXPECT_EQ(c.status(), Status::failed);

  // The size announced must be the size sent.
  (void)c.upload(0x1008, 0, 0.0);
  ASSERT_TRUE(c.on_response(co::sdo_upload_initiate(1, 0x1008, 0, 10), 0));
  r = c.on_response(
      co::sdo_segment(1, co::SdoCommand::upload_segment_response, false, true, seg, 3), 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(as_sdo(*r).abort_code, co::sdo_abort_code::kLengthMismatch);
}

}  // namespace
}  // namespace akfilc::drive
