#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include <akfilc/reference/reference.hpp>

using namespace akfilc;

TEST(Reference, PaperProfile) {
  const Reference r = paper_reference(200);
  ASSERT_EQ(r.samples(), 200);
  ASSERT_EQ(r.axes(), 2);
  EXPECT_NEAR(r.start(0), 0.0, 1e-15);
  EXPECT_NEAR(r.start(1), 0.02, 1e-15);  // r2(0) = 0.02: Y starts on the reference
  EXPECT_NEAR(r.table()(50, 0), 0.2 * std::sin(2 * M_PI * 0.25 + M_PI), 1e-15);
  EXPECT_NEAR(r.table()(200, 1), 0.01 + 0.02 * std::sin(3 * M_PI + 0.5 * M_PI), 1e-15);
  EXPECT_EQ(r.tracked(0).size(), 200);
}

namespace {
std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(Reference, CsvWithHeaderAndComments) {
  const auto path = write_temp("ref_ok.csv", "# a comment\nx,y\n0,0.02\n0.1,0.03\n0.2, 0.04\n");
  const Reference r = load_reference_csv(path, 2);
  EXPECT_EQ(r.samples(), 2);
  EXPECT_DOUBLE_EQ(r.table()(2, 1), 0.04);
}

TEST(Reference, CsvErrorsNameFileAndLine) {
  const auto path = write_temp("ref_bad.csv", "x,y\n0,0\n0.1,abc\n");
  try {
    load_reference_csv(path, 2);
    FAIL() << "expected an error";
  } catch (const ReferenceError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("abc"), std::string::npos) << e.what();
  }
  const auto cols = write_temp("ref_cols.csv", "0,0\n0.1\n");
  try {
    load_reference_csv(cols, 2);
    FAIL() << "expected an error";
  } catch (const ReferenceError& e) {
    EXPECT_NE(std::string(e.what()).find(cols + ":2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_reference_csv(write_temp("ref_short.csv", "0,0\n"), 2), ReferenceError);
  EXPECT_THROW(load_reference_csv(write_temp("ref_nan.csv", "0,0\nnan,0\n"), 2), ReferenceError);
  EXPECT_THROW(load_reference_csv("/nonexistent/ref.csv", 2), ReferenceError);
}
