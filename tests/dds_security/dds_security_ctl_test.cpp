// akf-ilc-ctl on the same test PKI (label dds): the operator command line of docs/operations.md,
//   akf-ilc-ctl --dds-config OUT_DIR/operator.xml --domain N --machine ID stop
// stops the secure daemon (exit 0 both), while the same command with the observer's or the
// unsecured configuration fails and leaves the daemon running.
#include <string>

#include <gtest/gtest.h>

#include "security_harness.hpp"

using namespace akfilc;
using namespace akfilc::test::security;

namespace {

const std::string kCtl = AKFILC_CTL_PATH;

test::ExitStatus ctl(const std::string& dir, const std::string& name, const std::string& xml,
                     int domain) {
  return run({kCtl, "--dds-config", xml, "--domain", std::to_string(domain), "--machine", kMachine,
              "stop"},
             dir + "/ctl-" + name + ".log");
}

}  // namespace

TEST(DdsSecurityCtl, OnlyTheOperatorsConfigurationStopsTheSecureDaemon) {
  constexpr int kDomain = 186;
  const std::string dir = test::fresh_dir("dds_security_ctl");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  Daemon d(dir, kDomain, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();

  const std::string plain = test::source_path("config/dds/loopback.xml");
  for (const auto& [name, xml] : {std::pair<std::string, std::string>{"unsecured", plain},
                                  {"observer", pki + "/observer.xml"}}) {
    const std::size_t before = trials_in(d.log());
    const test::ExitStatus st = ctl(dir, name, xml, kDomain);
    std::printf("[ ctl ] %s: %s: %s", name.c_str(), test::describe(st).c_str(),
                test::slurp(dir + "/ctl-" + name + ".log").c_str());
    EXPECT_TRUE(st.exited && st.code != 0) << name << ": " << test::describe(st);
    EXPECT_TRUE(d.proc().running()) << name << "\n" << d.log();
    EXPECT_EQ(d.log().find("stop command"), std::string::npos) << name << "\n" << d.log();
    // It goes on with its trials.
    EXPECT_TRUE(test::wait_until([&] { return trials_in(d.log()) >= before + 2; }, 30.0))
        << name << "\n"
        << d.log();
  }

  const test::ExitStatus st = ctl(dir, "operator", pki + "/operator.xml", kDomain);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n"
                                         << test::slurp(dir + "/ctl-operator.log") << d.log();
  const test::ExitStatus daemon = d.proc().wait(30.0);
  EXPECT_TRUE(daemon.exited && daemon.code == 0) << test::describe(daemon) << "\n" << d.log();
  EXPECT_NE(d.log().find("command stop"), std::string::npos) << d.log();
}
