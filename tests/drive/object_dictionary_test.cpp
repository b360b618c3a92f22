// The simulated drive's object dictionary and SDO server: the abort codes a real drive answers,
// the PDO mapping rules, and segmented transfers through the master's SDO client.

#include <string>

#include <gtest/gtest.h>

#include <akfilc/drive/sdo_client.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

using namespace akfilc;
using namespace akfilc::drive;
namespace co = can::canopen;
namespace ac = can::canopen::sdo_abort_code;

namespace {

std::uint32_t write_u(ObjectDictionary& od, std::uint16_t i, std::uint8_t s, std::uint32_t v,
                      std::size_t n) {
  const std::uint8_t b[4] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                             static_cast<std::uint8_t>(v >> 16),
                             static_cast<std::uint8_t>(v >> 24)};
  return od.write(i, s, b, n);
}

TEST(DriveDictionary, AnswersTheAbortCodesOfCiA301) {
  ObjectDictionary od = make_drive_dictionary(3, DriveIdentity{}, 0.1);
  std::vector<std::uint8_t> out;
  EXPECT_EQ(od.read(0x2FFF, 0, out), ac::kNoObject);
  EXPECT_EQ(od.read(0x1018, 9, out), ac::kNoSubindex);
  EXPECT_EQ(write_u(od, 0x1018, 1, 5, 4), ac::kReadOnly);
  EXPECT_EQ(write_u(od, 0x1000, 0, 5, 4), ac::kReadOnly) << "constant";
  EXPECT_EQ(write_u(od, 0x1017, 0, 5, 4), ac::kLengthTooHigh);
  EXPECT_EQ(write_u(od, 0x1017, 0, 5, 1), ac::kLengthTooLow);
  EXPECT_EQ(write_u(od, 0x6072, 0, 3001, 2), ac::kValueTooHigh);
  EXPECT_EQ(write_u(od, 0x60C2, 2, 0x40, 1), ac::kValueTooHigh) << "index above 63";
  EXPECT_EQ(write_u(od, 0x6060, 0, 9, 1), ac::kInvalidValue) << "csv: a mode the node lacks";
  EXPECT_EQ(write_u(od, 0x6060, 0, 8, 1), 0U) << "csp";
  EXPECT_EQ(write_u(od, 0x1600, 2, 0x607A0020, 4), ac::kDeviceState) << "RPDO1 still valid";
  ASSERT_EQ(od.read(0x1018, 4, out), 0U);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{0x03, 0x10, 0, 0})) << "serial: base + node id";
  EXPECT_EQ(write_u(od, 0x6060, 0, 0xFF, 1), 0U);
  EXPECT_EQ(od.get(0x6060, 0), -1) << "INTEGER8 sign-extended";
}

TEST(DriveDictionary, PdoMappingChangesOnlyAsCiA301Prescribes) {
  ObjectDictionary od = make_drive_dictionary(1, DriveIdentity{}, 0.1);
  // While the PDO is valid its mapping is fixed.
  EXPECT_EQ(write_u(od, 0x1A00, 0, 0, 1), ac::kDeviceState);
  EXPECT_EQ(write_u(od, 0x1800, 1, 0x80000182, 4), ac::kInvalidValue) << "another node's COB-ID";
  ASSERT_EQ(write_u(od, 0x1800, 1, 0x80000181, 4), 0U);
  EXPECT_EQ(write_u(od, 0x1A00, 1, 0x60410010, 4), ac::kDeviceState) << "count not yet 0";
  ASSERT_EQ(write_u(od, 0x1A00, 0, 0, 1), 0U);
  EXPECT_EQ(write_u(od, 0x1A00, 1, 0x60770010, 4), ac::kNotMappable);
  EXPECT_EQ(write_u(od, 0x1A00, 0, 4, 1), ac::kPdoLength);
  EXPECT_EQ(write_u(od, 0x1A00, 1, 0x60410010, 4), 0U);
}

// The master's client against the drive's server, frame by frame.
struct Link {
  ObjectDictionary od = make_drive_dictionary(5, DriveIdentity{}, 0.1);
  SdoServer server{5, {}};
  SdoClient client{5, SdoTiming{}};
  int frames = 0;
  void run(can::Frame f) {
    for (int i = 0; i < 100; ++i) {
      ++frames;
      std::uint32_t written = 0;
      const co::DecodeResult decoded = co::decode(f);
      const auto* req = decoded.get<co::Sdo>();
      ASSERT_NE(req, nullptr);
      const auto reply = server.on_request(*req, od, written);
      ASSERT_TRUE(reply.has_value());
      const co::DecodeResult answer = co::decode(*reply);
      const auto* resp = answer.get<co::Sdo>();
      ASSERT_NE(resp, nullptr);
      const auto next = client.on_response(*resp, 0.0);
      if (!next) return;
      f = *next;
    }
    FAIL() << "no end";
  }
};

TEST(DriveDictionary, SegmentedUploadAndDownloadThroughTheClient) {
  Link l;
  l.run(l.client.upload(0x1008, 0, 0.0));
  ASSERT_EQ(l.client.status(), SdoClient::Status::done);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(l.client.data()), l.client.size()),
            "akf-ilc simulated drive");
  EXPECT_EQ(l.frames, 5) << "initiate + 4 segments of 7, 7, 7, 2 bytes";
  const std::string label = "gantry axis X, left";
  l.run(l.client.download(0x2100, 0, reinterpret_cast<const std::uint8_t*>(label.data()),
                          label.size(), 0.0));
  ASSERT_EQ(l.client.status(), SdoClient::Status::done);
  l.run(l.client.upload(0x2100, 0, 0.0));
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(l.client.data()), l.client.size()), label);
  // A string too long for the object: aborted when the last segment is in.
  const std::string too_long(40, 'x');
  l.run(l.client.download(0x2100, 0, reinterpret_cast<const std::uint8_t*>(too_long.data()),
                          too_long.size(), 0.0));
  EXPECT_EQ(l.client.status(), SdoClient::Status::failed);
  EXPECT_EQ(l.client.abort_code(), ac::kLengthTooHigh);
  // A read-only string refuses a segmented download at once.
  l.run(l.client.download(0x1008, 0, reinterpret_cast<const std::uint8_t*>(label.data()),
                          label.size(), 0.0));
  EXPECT_EQ(l.client.abort_code(), ac::kReadOnly);
}

}  // namespace
