// DDS Security (label dds): the real akf-ilcd on a test PKI made by tools/make-dds-pki (in a
// temporary directory, each test its own domain, loopback only), and peers written here with
// Cyclone's C API in this process:
//   - an unsecured participant (config/dds/loopback.xml) neither reads the state nor commands;
//   - the observer identity (authenticated, may only subscribe) reads the state but cannot send
//     a command;
//   - the observer with forged permissions (its own certificate, a permissions document granting
//     commands signed by a CA of its own) is refused by the daemon itself, so the guard is not
//     only the local check in the sender's library;
//   - the operator identity sends STOP: accepted, the daemon exits 0. Its discovery time (from
//     creating the participant to the first state sample) is printed, and compared with the same
//     daemon on the unsecured loopback configuration;
//   - the daemon's secure XML on a domain its governance does not name: refused, it does not run.
// Every refused peer is followed by the operator in the same run: the daemon was reachable all
// along, so "nothing arrived" is the security's doing and not a broken setup.
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "security_harness.hpp"
#include <akfilc/dds/domain.hpp>

using namespace akfilc;
using namespace test::security;

namespace {

/// Takes every valid sample of `reader` (of type T) and hands it to `f`; returns how many.
template <typename T>
int take_all(dds_entity_t reader, const std::function<void(const T&)>& f = {}) {
  constexpr int kMax = 16;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  int total = 0;
  while (true) {
    const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      ++total;
      if (f) f(*static_cast<const T*>(samples[i]));
    }
    dds_return_loan(reader, samples, n);
    if (n < kMax) break;
  }
  return total;
}

dds_return_t write_command(dds_entity_t writer, const std::string& request_id,
                           akfilc_dds_CommandKind kind) {
  akfilc_dds_Command c{};
  c.machine_id = dds::dup(kMachine);
  c.request_id = dds::dup(request_id);
  c.sender = dds::dup("dds_security_test");
  c.kind = kind;
  c.trials = 0;
  const dds_return_t rc = dds_write(writer, &c);
  akfilc_dds_Command_free(&c, DDS_FREE_CONTENTS);
  return rc;
}

std::uint32_t publications_matched(dds_entity_t writer) {
  dds_publication_matched_status_t st{};
  return dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK ? st.current_count : 0;
}

std::uint32_t subscriptions_matched(dds_entity_t reader) {
  dds_subscription_matched_status_t st{};
  return dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK ? st.current_count : 0;
}

/// What a peer that must get nothing saw while it tried for `window_ms`.
struct Refused {
  int states = 0;                    ///< akfilc/state samples received
  int replies = 0;                   ///< command replies received
  std::uint32_t writer_matched = 0;  ///< daemon's command readers matched by our writer
  std::uint32_t state_matched = 0;   ///< daemon's state writers matched by our reader
  std::size_t trials_before = 0, trials_after = 0;
};

/// Keeps writing STOP (request id `request_id`) on `writer` (if any) for `window_ms`, counting
/// what arrives on `state_reader` and `reply_reader` (0: not created).
Refused try_to_stop(Daemon& d, dds_entity_t writer, dds_entity_t state_reader,
                    dds_entity_t reply_reader, const std::string& request_id,
                    int window_ms = 3000) {
  Refused r;
  r.trials_before = trials_in(d.log());
  const auto t0 = Clock::now();
  while (ms_since(t0) < window_ms) {
    if (writer > 0) write_command(writer, request_id, akfilc_dds_STOP);
    if (state_reader > 0) r.states += take_all<akfilc_dds_ControllerState>(state_reader);
    if (reply_reader > 0) r.replies += take_all<akfilc_dds_CommandReply>(reply_reader);
    sleep_ms(100);
  }
  if (writer > 0) r.writer_matched = publications_matched(writer);
  if (state_reader > 0) r.state_matched = subscriptions_matched(state_reader);
  r.trials_after = trials_in(d.log());
  return r;
}

/// The daemon is unaffected: still running, still reporting trials, and it logged no command.
void expect_ignored(Daemon& d, const Refused& r, const std::string& request_id) {
  EXPECT_TRUE(d.proc().running()) << d.log();
  EXPECT_GE(r.trials_after, r.trials_before + 2)
      << "the trials did not go on (" << r.trials_before << " -> " << r.trials_after << ")\n"
      << d.log();
  const std::string log = d.log();
  EXPECT_EQ(log.find(request_id), std::string::npos) << "the daemon saw the command:\n" << log;
  EXPECT_EQ(log.find("stop command"), std::string::npos) << log;
  EXPECT_EQ(r.replies, 0) << "a reply arrived";
}

struct OperatorRun {
  double participant_ms = -1;  ///< creating the domain and participant (security: plugins, certs)
  double first_state_ms = -1;  ///< from before the participant to the first state sample
  double command_matched_ms = -1;  ///< ... to the daemon's command reader matched
  double reply_ms = -1;            ///< from the write of STOP to its reply
  bool accepted = false;
  std::string reason;
  akfilc_dds_Lifecycle state_seen = akfilc_dds_INIT;
};

/// A peer on `xml` that reads the state and sends STOP as `request_id`; waits for the reply.
OperatorRun stop_with(int domain, const std::string& xml, const std::string& request_id) {
  OperatorRun o;
  const auto t0 = Clock::now();
  dds::Participant p(domain, xml);
  o.participant_ms = ms_since(t0);
  const dds_entity_t state = dds::create_reader(p.get(), dds::TopicKind::state);
  const dds_entity_t replies = dds::create_reader(p.get(), dds::TopicKind::command_reply);
  const dds_entity_t commands = dds::create_writer(p.get(), dds::TopicKind::command);
  const bool got_state = test::wait_until(
      [&] {
        take_all<akfilc_dds_ControllerState>(state, [&](const akfilc_dds_ControllerState& s) {
          if (o.first_state_ms < 0 && s.machine_id != nullptr && kMachine == s.machine_id) {
            o.first_state_ms = ms_since(t0);
            o.state_seen = s.state;
          }
        });
        return o.first_state_ms >= 0;
      },
      30.0, 0.001);
  if (!got_state) return o;
  // The command is volatile: written before the daemon's reader has matched, it would be lost.
  if (!test::wait_until(
          [&] { return publications_matched(commands) > 0 && subscriptions_matched(replies) > 0; },
          30.0, 0.001))
    return o;
  o.command_matched_ms = ms_since(t0);
  const auto sent = Clock::now();
  dds::check(write_command(commands, request_id, akfilc_dds_STOP), "write STOP");
  test::wait_until(
      [&] {
        take_all<akfilc_dds_CommandReply>(replies, [&](const akfilc_dds_CommandReply& r) {
          if (r.request_id != nullptr && request_id == r.request_id && o.reply_ms < 0) {
            o.reply_ms = ms_since(sent);
            o.accepted = r.accepted;
            o.reason = r.reason != nullptr ? r.reason : "";
          }
        });
        return o.reply_ms >= 0;
      },
      10.0, 0.001);
  return o;
}

/// The operator stops the daemon: the reply says accepted and the daemon exits 0.
OperatorRun expect_operator_stops(Daemon& d, int domain, const std::string& xml,
                                  const std::string& request_id) {
  const OperatorRun o = stop_with(domain, xml, request_id);
  EXPECT_GE(o.first_state_ms, 0) << "the peer on " << xml << " got no state:\n" << d.log();
  EXPECT_GE(o.command_matched_ms, 0) << "the command writer matched no reader:\n" << d.log();
  EXPECT_GE(o.reply_ms, 0) << "no reply to STOP:\n" << d.log();
  EXPECT_TRUE(o.accepted) << o.reason;
  const test::ExitStatus st = d.proc().wait(30.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.log();
  const std::string log = d.log();
  EXPECT_NE(log.find("command stop"), std::string::npos) << log;
  EXPECT_NE(log.find(request_id), std::string::npos) << log;
  return o;
}

void report(const char* what, const OperatorRun& o) {
  std::printf(
      "[ discovery ] %s: participant %.1f ms, first state sample %.1f ms, command writer matched "
      "%.1f ms, STOP reply %.1f ms\n",
      what, o.participant_ms, o.first_state_ms, o.command_matched_ms, o.reply_ms);
  std::fflush(stdout);
  ::testing::Test::RecordProperty("participant_ms", std::to_string(o.participant_ms));
  ::testing::Test::RecordProperty("first_state_ms", std::to_string(o.first_state_ms));
  ::testing::Test::RecordProperty("command_matched_ms", std::to_string(o.command_matched_ms));
  ::testing::Test::RecordProperty("reply_ms", std::to_string(o.reply_ms));
}

}  // namespace

// (c) The operator: authenticated, allowed to publish akfilc/command. Its STOP is accepted and
// the daemon exits 0; the time to the first state sample is the discovery time with security.
TEST(DdsSecurity, OperatorStopsTheDaemonAndItExitsZero) {
  constexpr int kDomain = 180;
  const std::string dir = test::fresh_dir("dds_security_operator");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  Daemon d(dir, kDomain, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();
  const OperatorRun o = expect_operator_stops(d, kDomain, pki + "/operator.xml", "op-stop-1");
  EXPECT_TRUE(o.state_seen == akfilc_dds_RUNNING || o.state_seen == akfilc_dds_LEARNING ||
              o.state_seen == akfilc_dds_HOMING)
      << dds::to_string(o.state_seen);
  report("with DDS Security", o);
}

// The same on config/dds/loopback.xml (no security): the baseline of the discovery time, and the
// proof that the unsecured peer of the next test would have been heard without security.
TEST(DdsSecurity, BaselineWithoutSecurityTheSamePeerStopsTheDaemon) {
  constexpr int kDomain = 181;
  const std::string dir = test::fresh_dir("dds_security_baseline");
  const std::string plain = test::source_path("config/dds/loopback.xml");
  Daemon d(dir, kDomain, plain);
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();
  const OperatorRun o = expect_operator_stops(d, kDomain, plain, "plain-stop-1");
  report("without security", o);
}

// (a) An unsecured participant on the same domain: it sees nothing of the daemon, and its STOP
// never reaches it.
TEST(DdsSecurity, UnsecuredParticipantCannotReadTheStateNorStopTheDaemon) {
  constexpr int kDomain = 182;
  const std::string dir = test::fresh_dir("dds_security_unsecured");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  Daemon d(dir, kDomain, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();
  {
    dds::Participant p(kDomain, test::source_path("config/dds/loopback.xml"));
    const dds_entity_t state = dds::create_reader(p.get(), dds::TopicKind::state);
    const dds_entity_t replies = dds::create_reader(p.get(), dds::TopicKind::command_reply);
    const dds_entity_t commands = dds::create_writer(p.get(), dds::TopicKind::command);
    const Refused r = try_to_stop(d, commands, state, replies, "unsecured-stop-1");
    EXPECT_EQ(r.states, 0) << "the unsecured peer read akfilc/state";
    EXPECT_EQ(r.state_matched, 0u);
    EXPECT_EQ(r.writer_matched, 0u) << "the unsecured command writer matched the daemon";
    expect_ignored(d, r, "unsecured-stop-1");
  }  // the unsecured participant goes before the operator's is created (one domain per process)
  expect_operator_stops(d, kDomain, pki + "/operator.xml", "op-stop-after-unsecured");
}

// (b) The observer: authenticated, reads the state, but may not publish akfilc/command. Its
// library refuses the command writer (or, if it did not, the daemon would never get the command).
TEST(DdsSecurity, ObserverReadsTheStateButCannotStopTheDaemon) {
  constexpr int kDomain = 183;
  const std::string dir = test::fresh_dir("dds_security_observer");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  Daemon d(dir, kDomain, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();
  {
    dds::Participant p(kDomain, pki + "/observer.xml");
    const dds_entity_t state = dds::create_reader(p.get(), dds::TopicKind::state);
    const dds_entity_t replies = dds::create_reader(p.get(), dds::TopicKind::command_reply);
    // Step by step, to see which one security refuses: the topic, or the writer on it.
    dds_qos_t* q = dds::topic_qos(dds::TopicKind::command);
    const dds_entity_t topic =
        dds_create_topic(p.get(), &akfilc_dds_Command_desc, "akfilc/command", q, nullptr);
    const dds_entity_t writer =
        topic > 0 ? dds_create_writer(p.get(), topic, q, nullptr) : dds_entity_t{0};
    dds_delete_qos(q);
    std::printf("[ observer  ] akfilc/command topic: %s, writer: %s\n",
                topic > 0 ? "created" : dds_strretcode(topic),
                topic <= 0   ? "-"
                : writer > 0 ? "created"
                             : dds_strretcode(writer));
    std::fflush(stdout);
    EXPECT_TRUE(topic <= 0 || writer <= 0)
        << "the observer's library let it create a command writer (the daemon must still refuse "
           "it: see the counts below)";
    if (topic < 0) {
      EXPECT_EQ(topic, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
    } else if (writer < 0) {
      EXPECT_EQ(writer, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
    }
    const Refused r = try_to_stop(d, writer > 0 ? writer : 0, state, replies, "observer-stop-1");
    // Authenticated and allowed to subscribe: it does see the daemon's state.
    EXPECT_GE(r.states, 1) << "the observer got no state:\n" << d.log();
    EXPECT_EQ(r.writer_matched, 0u);
    expect_ignored(d, r, "observer-stop-1");
  }
  expect_operator_stops(d, kDomain, pki + "/operator.xml", "op-stop-after-observer");
}

// The observer's certificate with a permissions document that grants commands, signed by a
// permissions CA of its own (and governance signed by it too, so its own library agrees): its
// library creates the command writer, and the daemon, checking the document against the real
// permissions CA, refuses the participant. The guard holds against a peer that lies to itself.
TEST(DdsSecurity, ObserverWithForgedPermissionsIsRefusedByTheDaemon) {
  constexpr int kDomain = 184;
  const std::string dir = test::fresh_dir("dds_security_forged");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  const std::string rogue = dir + "/rogue";
  const std::string script =
      "set -euo pipefail\n"
      "mkdir -p '" +
      rogue + "' && cd '" + rogue +
      "'\n"
      "openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out ca.key\n"
      "openssl req -x509 -new -key ca.key -subj '/O=akf-ilc test PKI/CN=rogue permissions CA' "
      "-days 2 -addext keyUsage=critical,keyCertSign,digitalSignature -out ca.pem\n"
      // The operator's rights, bound to the observer's subject.
      "sed -e 's/CN=operator,/CN=observer,/' -e 's/grant name=\"operator\"/grant "
      "name=\"observer\"/' '" +
      pki +
      "/permissions/operator.xml' > permissions.xml\n"
      "grep -q 'CN=observer,' permissions.xml\n"
      "openssl smime -sign -text -in permissions.xml -out permissions.p7s -signer ca.pem "
      "-inkey ca.key\n"
      "openssl smime -sign -text -in '" +
      pki +
      "/governance.xml' -out governance.p7s "
      "-signer ca.pem -inkey ca.key\n"
      "sed -e 's#file:" +
      pki + "/ca/permissions_ca.pem#file:" + rogue +
      "/ca.pem#' "
      "-e 's#file:" +
      pki + "/governance.p7s#file:" + rogue +
      "/governance.p7s#' "
      "-e 's#file:" +
      pki + "/permissions/observer.p7s#file:" + rogue +
      "/permissions.p7s#' "
      "'" +
      pki +
      "/observer.xml' > forged.xml\n"
      "grep -c 'file:" +
      rogue + "' forged.xml | grep -qx 3\n";
  const auto st = run({"bash", "-c", script}, dir + "/forge.log");
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << test::slurp(dir + "/forge.log");

  Daemon d(dir, kDomain, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  ASSERT_TRUE(d.wait_running()) << d.log();
  {
    dds::Participant p(kDomain, rogue + "/forged.xml");
    const dds_entity_t state = dds::create_reader(p.get(), dds::TopicKind::state);
    const dds_entity_t replies = dds::create_reader(p.get(), dds::TopicKind::command_reply);
    // Its own (forged) permissions allow it: the local check passes.
    const dds_entity_t commands = dds::create_writer(p.get(), dds::TopicKind::command);
    const Refused r = try_to_stop(d, commands, state, replies, "forged-stop-1");
    EXPECT_EQ(r.states, 0) << "the forged peer read akfilc/state";
    EXPECT_EQ(r.writer_matched, 0u) << "the forged command writer matched the daemon";
    expect_ignored(d, r, "forged-stop-1");
  }
  expect_operator_stops(d, kDomain, pki + "/operator.xml", "op-stop-after-forged");
}

// The daemon's secure XML with a dds.domain_id its governance does not name: the participant is
// refused and the daemon does not run (no trial, no exit 0), rather than running unsecured or
// on Cyclone's defaults. (The XML says Domain Id="any" so that its <Security> always applies.)
TEST(DdsSecurity, DomainOutsideTheGovernanceIsRefusedAndTheDaemonDoesNotRun) {
  constexpr int kDomain = 185;
  const std::string dir = test::fresh_dir("dds_security_wrong_domain");
  const std::string pki = make_pki(dir, kDomain);
  ASSERT_FALSE(HasFailure());
  Daemon d(dir, kDomain + 1, pki + "/akf-ilcd.xml");
  ASSERT_TRUE(d.proc().started());
  const test::ExitStatus st = d.proc().wait(60.0);
  EXPECT_FALSE(st.timed_out) << d.log();
  EXPECT_FALSE(st.exited && st.code == 0) << d.log();
  EXPECT_EQ(trials_in(d.log()), 0u) << d.log();
  EXPECT_NE(d.log().find("governance"), std::string::npos) << d.log();
  std::printf("[ wrong domain ] the daemon ended: %s\n", test::describe(st).c_str());
}
