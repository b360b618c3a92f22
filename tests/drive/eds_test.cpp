// EDS files (CiA 306): the shipped one of the simulated drive against its dictionary and against
// what akf-ilcd writes, and broken copies, each refused naming the object and what is wrong.

#include <array>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <akfilc/drive/eds.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

using namespace akfilc;
using namespace akfilc::drive;

namespace {

const std::string kShipped = std::string(AKFILC_SOURCE_DIR) + "/config/eds/akf-ilc-drive-sim.eds";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A copy of the shipped EDS with `from` replaced by `to` (which must occur).
std::string broken_copy(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = slurp(kShipped);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const auto path = std::filesystem::path(::testing::TempDir()) / (name + ".eds");
  std::ofstream(path) << text;
  return path.string();
}

std::vector<CommissioningStep> default_plan() {
  CommissioningConfig c;
  c.node = 1;
  c.writes = {{0x6065, 0, 4, 2000, 0x0007}};
  return commissioning_plan(c);
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += s + "\n";
  return out;
}

TEST(Eds, TheShippedFileDescribesTheSimulatedDrivesDictionary) {
  const Eds eds = Eds::load(kShipped);
  const ObjectDictionary od = make_drive_dictionary(1, DriveIdentity{}, 0.1);
  for (const OdEntry& e : od.entries()) {
    const EdsObject* o = eds.find(e.index, e.subindex);
    ASSERT_NE(o, nullptr) << std::hex << e.index << ":" << int(e.subindex);
    EXPECT_EQ(o->data_type, od_type_code(e.type)) << std::hex << e.index << ":" << int(e.subindex);
    const char* access = e.access == OdAccess::ro         ? "ro"
                         : e.access == OdAccess::wo       ? "wo"
                         : e.access == OdAccess::constant ? "const"
                                                          : "rw";
    EXPECT_EQ(o->access, access) << std::hex << e.index << ":" << int(e.subindex);
  }
  EXPECT_EQ(eds.vendor_id, DriveIdentity{}.vendor_id);
  EXPECT_EQ(eds.product_code, DriveIdentity{}.product_code);
  EXPECT_EQ(eds.revision, DriveIdentity{}.revision);
}

// CiA 306 writes a node-id relative value as $NODEID+n: python-canopen (tests/interop) read the
// bare "$NODEID" of 0x2002 as no DefaultValue at all.
TEST(Eds, NodeIdRelativeDefaultsOfTheShippedFileAreTheNodeIdPlusANumber) {
  std::istringstream in(slurp(kShipped));
  const std::regex form(R"(DefaultValue=\$NODEID\+(0x[0-9A-Fa-f]+|[0-9]+))");
  int relative = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find("$NODEID") == std::string::npos) continue;
    ++relative;
    EXPECT_TRUE(std::regex_match(line, form)) << line;
  }
  EXPECT_EQ(relative, 3) << "0x1400:01, 0x1800:01 and 0x2002:00 depend on the node id";
}

TEST(Eds, TheShippedFileHasEveryObjectAkfIlcdWrites) {
  EXPECT_EQ(joined(check_against_eds(Eds::load(kShipped), default_plan())), "");
}

TEST(Eds, TheShippedFileHasTheTargetPositionTheCspMappingNames) {
  CommissioningConfig c;
  c.node = 1;
  c.mode = can::canopen::kModeCsp;
  EXPECT_EQ(joined(check_against_eds(Eds::load(kShipped), commissioning_plan(c))), "");
}

TEST(Eds, AMappedObjectMustBeThereMappableAndOfTheMappedLength) {
  CommissioningConfig c;
  c.node = 1;
  c.mode = can::canopen::kModeCsp;
  const std::string target = "ParameterName=Target position\nObjectType=0x7\nDataType=0x0004\n";
  const std::string maps = "0x1600:02 (RPDO1 mapping entry 2) maps 0x607A:00 (target position)";
  const std::vector<std::array<std::string, 4>> cases = {
      {"unmappable", "AccessType=rw\nDefaultValue=0\nPDOMapping=1\n\n[607D]",
       "AccessType=rw\nDefaultValue=0\nPDOMapping=0\n\n[607D]",
       maps + ", which the EDS does not allow in a PDO (PDOMapping=0)"},
      {"narrow", target, "ParameterName=Target position\nObjectType=0x7\nDataType=0x0003\n",
       maps + " with 32 bits; its DataType is INTEGER16 (0x0003)"},
      {"absent", "[607A]", "[607B]", maps + ", which is not in the EDS"},
  };
  for (const auto& [name, from, to, problem] : cases) {
    const auto problems =
        check_against_eds(Eds::load(broken_copy(name, from, to)), commissioning_plan(c));
    ASSERT_EQ(problems.size(), 1U) << name << ":\n" << joined(problems);
    EXPECT_EQ(problems[0], problem) << name;
  }
}

TEST(Eds, BrokenCopiesNameTheObjectAndWhatIsWrong) {
  struct Case {
    const char* name;
    std::string from, to, problem;
  };
  const std::vector<Case> cases = {
      {"missing", "[1017]\nParameterName=Producer heartbeat time", "[1017X]\nParameterName=x",
       "0x1017:00 (heartbeat producer time): not in the EDS; akf-ilcd writes it"},
      {"type", "ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0002",
       "ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0005",
       "0x60C2:02 (interpolation time index): DataType is UNSIGNED8 (0x0005), akf-ilcd writes "
       "INTEGER8 (0x0002)"},
      {"access",
       "ParameterName=Mapping entry 2\nObjectType=0x7\nDataType=0x0007\nAccessType=rw\n"
       "DefaultValue=0x60640020",
       "ParameterName=Mapping entry 2\nObjectType=0x7\nDataType=0x0007\nAccessType=ro\n"
       "DefaultValue=0x60640020",
       "0x1A00:02 (TPDO1 mapping entry 2): AccessType is ro; akf-ilcd writes it (needs rw, wo, "
       "rwr or rww)"},
      {"limit",
       "ParameterName=Following error window\nObjectType=0x7\nDataType=0x0007\n"
       "AccessType=rw\nDefaultValue=1000\n",
       "ParameterName=Following error window\nObjectType=0x7\nDataType=0x0007\n"
       "AccessType=rw\nDefaultValue=1000\nHighLimit=1500\n",
       "0x6065:00 (object): akf-ilcd writes 2000, outside the EDS's [, 1500]"},
      {"mode_unreadable",
       "ParameterName=Modes of operation display\nObjectType=0x7\n"
       "DataType=0x0002\nAccessType=ro",
       "ParameterName=Modes of operation display\nObjectType=0x7\nDataType=0x0002\nAccessType=wo",
       "0x6061:00 (modes of operation display): AccessType is wo; akf-ilcd reads it"},
  };
  for (const Case& c : cases) {
    const std::string path = broken_copy(c.name, c.from, c.to);
    const auto problems = check_against_eds(Eds::load(path), default_plan());
    ASSERT_EQ(problems.size(), 1U) << c.name << ":\n" << joined(problems);
    EXPECT_EQ(problems[0], c.problem) << c.name;
  }
}

TEST(Eds, AFileThatIsNoEdsIsRefusedNamingTheFile) {
  const std::string syntax = broken_copy("syntax", "[1017]", "[1017");
  try {
    (void)Eds::load(syntax);
    ADD_FAILURE() << "loaded";
  } catch (const EdsError& e) {
    EXPECT_NE(std::string(e.what()).find(syntax + ":"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("INI syntax error"), std::string::npos) << e.what();
  }
  const std::string no_type =
      broken_copy("no_type", "DataType=0x0006\nAccessType=rw\nDefaultValue=100",
                  "AccessType=rw\nDefaultValue=100");
  try {
    (void)Eds::load(no_type);
    ADD_FAILURE() << "loaded";
  } catch (const EdsError& e) {
    EXPECT_EQ(std::string(e.what()), no_type + ": [1017] has no DataType");
  }
  EXPECT_THROW((void)Eds::load("/nonexistent/drive.eds"), EdsError);
}

}  // namespace
