// Runs on every machine, with or without CAN in its kernel: either way, opening an interface
// that does not exist must fail with an error that names it and says why.
#include <cerrno>
#include <string>

#include <gtest/gtest.h>

#include <akfilc/can/socketcan_bus.hpp>

namespace akfilc::can {
namespace {

void expect_clear_error(const std::string& name, std::initializer_list<int> allowed) {
  SocketCanOptions o;
  o.interface = name;
  try {
    SocketCanBus bus(o);
    FAIL() << "opening '" << name << "' succeeded";
  } catch (const std::system_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'" + name + "'"), std::string::npos) << what;
    EXPECT_NE(what.find(e.code().message()), std::string::npos) << what;
    bool expected_code = false;
    for (int err : allowed) {
      expected_code = expected_code || e.code().value() == err;
    }
    EXPECT_TRUE(expected_code) << what;
    std::cout << "error as reported: " << what << "\n";
  }
}

TEST(SocketCanBus, MissingInterfaceGivesAClearError) {
  // ENODEV where the kernel has CAN, EAFNOSUPPORT where it has none (this project's CI).
  expect_clear_error("akfilcnone0", {ENODEV, EAFNOSUPPORT});
}

TEST(SocketCanBus, BadInterfaceNameGivesAClearError) {
  expect_clear_error("an-interface-name-too-long", {EINVAL});
  expect_clear_error("", {EINVAL});
}

}  // namespace
}  // namespace akfilc::can
