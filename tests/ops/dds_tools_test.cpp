// The operator tools' modules (label dds): JSON lines as a script reads them back, the
// convergence chart's scales and series, request ids, and the command client with nobody there.
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <akfilc/dds/client.hpp>
#include <akfilc/dds/convergence_plot.hpp>
#include <akfilc/dds/domain.hpp>
#include <akfilc/dds/json.hpp>

using namespace akfilc;
using nlohmann::json;

TEST(DdsJson, StringsAreEscapedAndReadBackExactly) {
  // Quotes, backslashes, newlines, tabs and control characters: a machine id is validated by
  // the daemon's loader, but a reason or version string is any remote writer's text.
  const std::string nasty = "a\"b\\c\nd\te\x01f/g\xc3\xa9";
  akfilc_dds_CommandReply r{};
  r.machine_id = dds::dup("gantry-1");
  r.request_id = dds::dup(nasty);
  r.accepted = false;
  r.reason = dds::dup(nasty);
  r.state = akfilc_dds_PAUSED;
  const std::string line = dds::to_json(r, 1234567890123456789LL);
  akfilc_dds_CommandReply_free(&r, DDS_FREE_CONTENTS);
  EXPECT_EQ(line.find('\n'), std::string::npos) << "one object must be one line: " << line;
  const json j = json::parse(line);
  EXPECT_EQ(j["topic"], "akfilc/command_reply");
  EXPECT_EQ(j["received_ns"].get<std::int64_t>(), 1234567890123456789LL);
  EXPECT_EQ(j["request_id"].get<std::string>(), nasty);
  EXPECT_EQ(j["reason"].get<std::string>(), nasty);
  EXPECT_EQ(j["accepted"], false);
  EXPECT_EQ(j["state"], "Paused");
}

TEST(DdsJson, InvalidUtf8IsReplacedNotPassedOnAsBrokenJson) {
  akfilc_dds_ControllerState s{};
  s.machine_id = dds::dup("m");
  s.fault = dds::dup("bad \xff\xfe byte");
  s.version = dds::dup("");
  s.config_hash = 0xfedcba9876543210ULL;
  const std::string line = dds::to_json(s, 1);
  akfilc_dds_ControllerState_free(&s, DDS_FREE_CONTENTS);
  const json j = json::parse(line);  // throws on invalid UTF-8 in the text
  EXPECT_EQ(j["fault"].get<std::string>().substr(0, 4), "bad ");
  EXPECT_NE(j["fault"].get<std::string>().find("\xef\xbf\xbd"), std::string::npos);  // U+FFFD
  // 64 bits exactly, which a JSON number would not keep in most readers.
  EXPECT_EQ(j["config_hash"], "0xfedcba9876543210");
  EXPECT_EQ(j["state"], "Init");
}

TEST(DdsJson, NanAndInfinitiesAreNullAndSequencesAreArrays) {
  akfilc_dds_TrialStatus s{};
  s.machine_id = dds::dup("gantry-1");
  s.axis = dds::dup("X");
  s.trial = 7;
  s.learned = false;
  s.mae = std::nan("");
  s.rms = std::numeric_limits<double>::infinity();
  s.max_error = -std::numeric_limits<double>::infinity();
  double theta[3] = {-0.9324, std::nan(""), 1e-300};
  s.theta._buffer = theta;
  s.theta._length = 3;
  s.theta._maximum = 3;
  s.predictor = dds::dup("not learned");
  s.trial_end_ns = 100;
  s.stamp_ns = 200;
  const std::string line = dds::to_json(s, 300);
  s.theta._buffer = nullptr;  // not ours to free
  s.theta._length = s.theta._maximum = 0;
  akfilc_dds_TrialStatus_free(&s, DDS_FREE_CONTENTS);
  const json j = json::parse(line);
  EXPECT_TRUE(j["mae"].is_null()) << line;
  EXPECT_TRUE(j["rms"].is_null()) << line;
  EXPECT_TRUE(j["max_error"].is_null()) << line;
  ASSERT_EQ(j["theta"].size(), 3U);
  EXPECT_DOUBLE_EQ(j["theta"][0].get<double>(), -0.9324);
  EXPECT_TRUE(j["theta"][1].is_null());
  EXPECT_DOUBLE_EQ(j["theta"][2].get<double>(), 1e-300);
  EXPECT_TRUE(j["theta_std"].is_array() && j["theta_std"].empty());
  EXPECT_EQ(j["trial"], 7);
  EXPECT_EQ(j["learned"], false);
  EXPECT_EQ(j["trial_end_ns"], 100);
  EXPECT_EQ(j["stamp_ns"], 200);
  EXPECT_EQ(j["received_ns"], 300);
  EXPECT_EQ(j["topic"], "akfilc/trial_status");
}

TEST(DdsJson, LoopStatsNestTheirWindowsAndAGoneInstanceSaysSo) {
  akfilc_dds_LoopStats s{};
  s.machine_id = dds::dup("m");
  s.trial = -1;
  s.since_start.wakeup_p99_us = 42.5;
  s.since_start.cycles = 18446744073709551615ULL;
  s.last_trial.exec_max_us = std::nan("");
  const json j = json::parse(dds::to_json(s, 5));
  akfilc_dds_LoopStats_free(&s, DDS_FREE_CONTENTS);
  EXPECT_DOUBLE_EQ(j["since_start"]["wakeup_p99_us"].get<double>(), 42.5);
  EXPECT_EQ(j["since_start"]["cycles"].get<std::uint64_t>(), 18446744073709551615ULL);
  EXPECT_TRUE(j["last_trial"]["exec_max_us"].is_null());
  const json g = json::parse(dds::instance_gone_json("akfilc/state", "m", "", false, 9));
  EXPECT_EQ(g["instance_state"], "no_writers");
  EXPECT_FALSE(g.contains("axis"));
  EXPECT_EQ(json::parse(dds::instance_gone_json("t", "m", "Y", true, 9))["axis"], "Y");
}

TEST(ConvergencePlot, DecadesCoverTheDataAndTrialTicksAreRound) {
  EXPECT_EQ(dds::log_decades(3e-6, 2e-3), (std::vector<int>{-6, -5, -4, -3, -2}));
  EXPECT_EQ(dds::log_decades(1e-4, 1e-4), (std::vector<int>{-4, -3}));
  EXPECT_EQ(dds::log_decades(2e-4, 3e-4), (std::vector<int>{-4, -3}));
  EXPECT_EQ(dds::linear_ticks(0, 5), (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(dds::linear_ticks(0, 57), (std::vector<std::int64_t>{0, 10, 20, 30, 40, 50}));
  EXPECT_EQ(dds::linear_ticks(0, 14), (std::vector<std::int64_t>{0, 2, 4, 6, 8, 10, 12, 14}));
  EXPECT_EQ(dds::linear_ticks(-1, 1), (std::vector<std::int64_t>{-1, 0, 1}));
  EXPECT_EQ(dds::linear_ticks(3, 1000),
            (std::vector<std::int64_t>{100, 200, 300, 400, 500, 600, 700, 800, 900, 1000}));
}

TEST(ConvergencePlot, AResetStartsANewSeriesAndARepeatedTrialReplacesItsPoint) {
  dds::ConvergenceLog log;
  for (int t = 0; t < 3; ++t) log.add("g", "X", t, 1e-3 / (t + 1));
  log.add("g", "X", 2, 5e-4);  // the same trial again (a late joiner's durable copy)
  log.add("g", "Y", 0, 2e-3);
  log.add("g", "X", 0, 1e-3);  // reset of learning
  log.add("g", "X", 1, 6e-4);
  const auto s = log.series();
  ASSERT_EQ(s.size(), 3U);
  EXPECT_EQ(s[0].label, "g X");
  ASSERT_EQ(s[0].points.size(), 3U);
  EXPECT_DOUBLE_EQ(s[0].points[2].second, 5e-4);
  EXPECT_EQ(s[1].label, "g X (run 2)");
  EXPECT_EQ(s[1].points.size(), 2U);
  EXPECT_EQ(s[2].label, "g Y");
  EXPECT_EQ(log.points(), 6U);
}

TEST(ConvergencePlot, SvgHasALinePerSeriesLabelledAxesAndLeavesOutWhatALogScaleCannotShow) {
  std::vector<dds::ConvergenceSeries> s(2);
  s[0].label = "m<1> X & co";
  s[0].points = {{0, 1e-3}, {1, 2e-4}, {2, 0.0}, {3, std::nan("")}, {4, 3e-5}};
  s[1].label = "m Y";
  s[1].points = {{0, 2e-3}, {4, 1e-4}};
  const std::string svg = dds::convergence_svg(s, "Convergence \"test\"");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0U);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto at = svg.find(what); at != std::string::npos; at = svg.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<polyline class=\"series\""), 2U);
  EXPECT_EQ(count("<circle"), 5U);  // 3 + 2: zero and NaN left out
  EXPECT_NE(svg.find(">m&lt;1&gt; X &amp; co</text>"), std::string::npos) << svg;
  EXPECT_NE(svg.find("Convergence &quot;test&quot;"), std::string::npos);
  // Decades 1e-5 .. 1e-2, labelled as powers of ten; 8 minor ticks in each of the 3 intervals.
  for (const int k : {-5, -4, -3, -2})
    EXPECT_NE(svg.find(">10<tspan dy=\"-7\" font-size=\"10\">" + std::to_string(k) + "</tspan>"),
              std::string::npos)
        << k;
  EXPECT_EQ(count("stroke=\"#eee\"/>") - 5U /* x grid: trials 0..4 */, 3U * 8U);
  EXPECT_NE(svg.find(">trial</text>"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  const std::string empty = dds::convergence_svg({}, "t");
  EXPECT_NE(empty.find("no trial status received"), std::string::npos);
}

TEST(RequestId, UniquePrintableAndShortEnoughForTheDaemon) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    const std::string id = dds::make_request_id();
    ASSERT_FALSE(id.empty());
    ASSERT_LE(id.size(), 128U) << id;
    for (const char c : id) ASSERT_TRUE(c > 0x20 && c < 0x7f) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000U);
}

TEST(CommandClient, NobodyOnTheDomainMeansNoDaemonAtTheTimeout) {
  dds::Participant p(108, std::string(AKFILC_SOURCE_DIR) + "/config/dds/loopback.xml");
  dds::CommandClient client(p.get());
  EXPECT_TRUE(client.discover(0.3, 0.1).empty());
  EXPECT_FALSE(client.find("gantry-sim", 0.2).has_value());
  dds::CommandRequest req;
  req.machine_id = "gantry-sim";
  req.kind = akfilc_dds_PAUSE;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = client.send(req, nullptr, 0.3);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, dds::CommandOutcome::Status::no_daemon);
  EXPECT_EQ(r.writes, 0);
  EXPECT_GE(s, 0.3);
  EXPECT_LT(s, 2.0);
}
