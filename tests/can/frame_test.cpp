#include <sstream>

#include <gtest/gtest.h>

#include <akfilc/can/frame.hpp>

namespace akfilc::can {
namespace {

TEST(Frame, EqualityIsWhatIsOnTheWire) {
  Frame a = Frame::standard(0x181, {1, 2, 3});
  Frame b = a;
  b.data[5] = 0xAA;  // beyond dlc: not sent
  b.timestamp = FrameClock::now();
  EXPECT_EQ(a, b);

  Frame c = a;
  c.data[2] = 4;
  EXPECT_NE(a, c);
  c = a;
  c.dlc = 2;
  EXPECT_NE(a, c);
  c = a;
  c.id = 0x182;
  EXPECT_NE(a, c);
  c = a;
  c.extended = true;
  EXPECT_NE(a, c);
  c = a;
  c.error = true;
  EXPECT_NE(a, c);
}

TEST(Frame, Validity) {
  EXPECT_TRUE(Frame::standard(0x7FF).valid());
  EXPECT_FALSE(Frame::standard(0x800).valid());
  EXPECT_TRUE(Frame::extended_id(0x1FFFFFFF).valid());
  EXPECT_FALSE(Frame::extended_id(0x20000000).valid());
  EXPECT_FALSE(Frame::standard(0x100, {1, 2, 3, 4, 5, 6, 7, 8, 9}).valid());
  Frame f = Frame::standard(0x100);
  f.dlc = 9;
  EXPECT_FALSE(f.valid());
  f.dlc = 0;
  f.remote = true;
  f.error = true;
  EXPECT_FALSE(f.valid());
}

TEST(Frame, PrintsLikeCandump) {
  EXPECT_EQ(to_string(Frame::standard(0x123, {0xDE, 0xAD, 0xBE, 0xEF})), "123#DEADBEEF");
  EXPECT_EQ(to_string(Frame::standard(0x80)), "080#");
  EXPECT_EQ(to_string(Frame::extended_id(0x1ABCDEF, {0})), "01ABCDEF#00");
  Frame r = Frame::standard(0x701);
  r.remote = true;
  EXPECT_EQ(to_string(r), "701#R");
  r.dlc = 1;
  EXPECT_EQ(to_string(r), "701#R1");
  Frame e;
  e.error = true;
  e.id = 0x40;
  e.dlc = 8;
  EXPECT_EQ(to_string(e), "20000040#0000000000000000");

  Frame t = Frame::standard(0x181, {1});
  t.timestamp =
      FrameClock::time_point(std::chrono::seconds(1700000000) + std::chrono::microseconds(42));
  std::ostringstream os;
  os << t;
  EXPECT_EQ(os.str(), "(1700000000.000042) 181#01");
}

TEST(Frame, ParsesWhatItPrints) {
  std::vector<Frame> frames = {
      Frame::standard(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), Frame::standard(0x80),
      Frame::standard(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}), Frame::extended_id(0x1ABCDEF, {0})};
  Frame r = Frame::standard(0x701);
  r.remote = true;
  r.dlc = 1;
  frames.push_back(r);
  Frame e;
  e.error = true;
  e.id = 0x204;
  e.dlc = 8;
  e.data[1] = 0x10;
  frames.push_back(e);
  for (const Frame& f : frames) {
    const auto parsed = parse_frame(to_string(f));
    ASSERT_TRUE(parsed.has_value()) << to_string(f);
    EXPECT_EQ(*parsed, f);
  }
}

TEST(Frame, ParsesCandumpLogLines) {
  const auto f = parse_frame("(1700000000.123456) vcan0 181#2706785634120000\n");
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(*f, Frame::standard(0x181, {0x27, 0x06, 0x78, 0x56, 0x34, 0x12, 0, 0}));
  ASSERT_TRUE(f->timestamp.has_value());
  EXPECT_EQ(f->timestamp->time_since_epoch(),
            std::chrono::seconds(1700000000) + std::chrono::microseconds(123456));
  EXPECT_EQ(parse_frame("123#11.22.33"), Frame::standard(0x123, {0x11, 0x22, 0x33}));
  const auto late = parse_frame("(9223372035.999999) vcan0 080#");  // the last whole second
  ASSERT_TRUE(late.has_value());
  EXPECT_EQ(late->timestamp->time_since_epoch(),
            std::chrono::seconds(9223372035) + std::chrono::microseconds(999999));
}

TEST(Frame, RejectsMalformedText) {
  for (const char* text :
       {"", "12#00", "1234#00", "123", "123#0", "123#GG", "800#00", "123#112233445566778899",
        "(17.1) vcan0 123#00", "(abc.123456) x 1#", "(1.000001) 123#00", "123#R9", "7FFFFFFF#00",
        // Beyond the clock's nanoseconds (year 2262): the conversion overflowed (tests/fuzz).
        "(170000000000000.123456) vcan0 080#", "(9223372037.000000) vcan0 080#"}) {
    EXPECT_FALSE(parse_frame(text).has_value()) << text;
  }
}

}  // namespace
}  // namespace akfilc::can
