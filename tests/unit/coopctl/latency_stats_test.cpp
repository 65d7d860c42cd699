// The statistics of `coopctl latency` and `coopctl bench`: percentiles, sequence gaps (with
// wraparound, restarts, late samples), inter-arrival jitter, per-topic figures, ddsperf parsing,
// the bench's record of returns, its stamps and its one-hop and chain tables.
#include "latency_stats.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench_stats.hpp"

namespace coop::coopctl::latency {
namespace {

TEST(Percentile, NearestRankPicksAMeasuredValue) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(percentile(v, 0.50), 50.0);
  EXPECT_EQ(percentile(v, 0.90), 90.0);
  EXPECT_EQ(percentile(v, 0.99), 99.0);
  EXPECT_EQ(percentile(v, 1.0), 100.0);
  EXPECT_EQ(percentile(v, 0.0), 1.0);
  EXPECT_EQ(percentile({7.0}, 0.99), 7.0);
  EXPECT_EQ(percentile({}, 0.5), 0.0);
  // Ten values: p50 is the 5th, p99 the 10th (ceil(9.9) = 10).
  EXPECT_EQ(percentile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.5), 5.0);
  EXPECT_EQ(percentile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.99), 10.0);
}

TEST(Summarize, UnsortedInputAndMoments) {
  const Distribution d = summarize({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(d.count, 4u);
  EXPECT_EQ(d.min, 1.0);
  EXPECT_EQ(d.max, 4.0);
  EXPECT_EQ(d.p50, 2.0);
  EXPECT_DOUBLE_EQ(d.mean, 2.5);
  EXPECT_DOUBLE_EQ(d.std, std::sqrt(1.25));
  EXPECT_LE(d.p50, d.p90);
  EXPECT_LE(d.p90, d.p99);
  EXPECT_LE(d.p99, d.max);
  const Distribution empty = summarize({});
  EXPECT_EQ(empty.count, 0u);
  EXPECT_EQ(empty.max, 0.0);
}

TEST(SequenceTracker, ConsecutiveHasNoLoss) {
  SequenceTracker t;
  for (std::uint64_t s = 1; s <= 100; ++s) t.add(s);
  EXPECT_EQ(t.received(), 100u);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.restarts(), 0u);
}

TEST(SequenceTracker, GapsCountMissingSamples) {
  SequenceTracker t;
  for (std::uint64_t s : {1, 2, 5, 6, 10}) t.add(s);
  EXPECT_EQ(t.received(), 5u);
  EXPECT_EQ(t.lost(), 2u + 3u);
}

TEST(SequenceTracker, ALateStartIsNotALoss) {
  SequenceTracker t;
  for (std::uint64_t s = 57; s <= 60; ++s) t.add(s);
  EXPECT_EQ(t.lost(), 0u);
}

TEST(SequenceTracker, WrapsAroundAt32Bits) {
  SequenceTracker t(32);
  const std::uint64_t top = (std::uint64_t{1} << 32) - 1;
  t.add(top - 1);
  t.add(top);
  t.add(0);
  t.add(1);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.restarts(), 0u);
  t.add(4);  // 2 and 3 lost after the wrap
  EXPECT_EQ(t.lost(), 2u);
  SequenceTracker gap(32);
  gap.add(top - 1);
  gap.add(1);  // top and 0 lost across the wrap
  EXPECT_EQ(gap.lost(), 2u);
  EXPECT_EQ(gap.restarts(), 0u);
}

TEST(SequenceTracker, WrapsAroundAt64Bits) {
  SequenceTracker t;
  const std::uint64_t top = ~std::uint64_t{0};
  t.add(top);
  t.add(0);
  t.add(1);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.restarts(), 0u);
}

TEST(SequenceTracker, WriterRestartStartsANewIncarnation) {
  SequenceTracker t;
  for (std::uint64_t s = 1; s <= 500; ++s) t.add(s);
  // The process was restarted under the same name: it counts from 1 again.
  for (std::uint64_t s = 1; s <= 10; ++s) t.add(s);
  EXPECT_EQ(t.restarts(), 1u);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.received(), 510u);
  EXPECT_EQ(t.last(), 10u);
  // The restarted writer's first samples were missed: not losses either.
  SequenceTracker late;
  for (std::uint64_t s = 1; s <= 100; ++s) late.add(s);
  for (std::uint64_t s = 4; s <= 8; ++s) late.add(s);
  EXPECT_EQ(late.restarts(), 1u);
  EXPECT_EQ(late.lost(), 0u);
}

TEST(SequenceTracker, FarBackwardStepIsARestart) {
  SequenceTracker t(64, 256);
  t.add(10);
  for (std::uint64_t s = 11; s <= 2000; ++s) t.add(s);
  t.add(1000);  // 1000 back: beyond the reorder window
  EXPECT_EQ(t.restarts(), 1u);
}

TEST(SequenceTracker, LateSampleFillsItsGap) {
  SequenceTracker t;
  t.add(1);
  t.add(2);
  t.add(4);
  EXPECT_EQ(t.lost(), 1u);
  t.add(3);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.late(), 1u);
  EXPECT_EQ(t.restarts(), 0u);
  EXPECT_EQ(t.received(), 4u);
}

TEST(SequenceTracker, DuplicateIsCountedNotReceived) {
  SequenceTracker t;
  t.add(1);
  t.add(2);
  t.add(2);
  EXPECT_EQ(t.duplicates(), 1u);
  EXPECT_EQ(t.received(), 2u);
  EXPECT_EQ(t.lost(), 0u);
}

TEST(InterArrival, SortedIntervalsInMicroseconds) {
  const auto v = inter_arrival_us({3'000'000, 1'000'000, 2'000'000, 4'500'000});
  ASSERT_EQ(v.size(), 3u);
  EXPECT_DOUBLE_EQ(v[0], 1000.0);
  EXPECT_DOUBLE_EQ(v[1], 1000.0);
  EXPECT_DOUBLE_EQ(v[2], 1500.0);
  EXPECT_TRUE(inter_arrival_us({5}).empty());
}

SampleStamp stamp(const std::string& sender, const std::string& key, std::uint64_t seq,
                  std::int64_t sent_ns, std::int64_t received_ns) {
  SampleStamp s;
  s.sender = sender;
  s.key = key;
  s.seq = seq;
  s.sent_ns = sent_ns;
  s.received_ns = received_ns;
  s.origin_ns = sent_ns;  // its own origin
  s.origin_sender = sender;
  s.origin_seq = seq;
  return s;
}

TEST(Collector, HopLatencyJitterAndLossesPerStream) {
  Collector c({"coop/b", "coop/a"});
  // 100 Hz, 50 us hop, perfectly periodic; robot 1 loses seq 3, robot 2 none.
  for (std::uint64_t i = 1; i <= 10; ++i) {
    const std::int64_t t = static_cast<std::int64_t>(i) * 10'000'000;
    if (i != 3) c.add("coop/a", stamp("ugv_1", "1", i, t, t + 50'000));
    c.add("coop/a", stamp("ugv_2", "2", i, t, t + 50'000));
  }
  c.add("coop/b", stamp("sim", "", 1, 0, 1000));
  const Report r = c.report();
  ASSERT_EQ(r.topics.size(), 2u);
  EXPECT_EQ(r.topics[0].topic, "coop/b");  // the given order
  const TopicFigures* a = r.find("coop/a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->samples, 19u);
  EXPECT_EQ(a->streams.size(), 2u);
  EXPECT_EQ(a->writers.size(), 2u);
  EXPECT_EQ(a->lost, 1u);
  EXPECT_DOUBLE_EQ(a->hop_us.p50, 50.0);
  EXPECT_DOUBLE_EQ(a->hop_us.max, 50.0);
  // Received rate per stream: robot 2 all ten samples at 100 Hz, robot 1 nine in 90 ms.
  EXPECT_NEAR(a->streams[1].rate_hz, 100.0, 1e-6);
  EXPECT_NEAR(a->streams[0].rate_hz, 8.0 / 0.09, 1e-6);
  EXPECT_NEAR(a->rate_hz, (100.0 + 8.0 / 0.09) / 2, 1e-6);
  // Stream 1 has one 20 ms interval among 10 ms ones: non-zero jitter; the same set gives the
  // same std.
  EXPECT_GT(a->jitter_us, 0.0);
  EXPECT_DOUBLE_EQ(a->jitter_us, a->inter_arrival_us.std);
  EXPECT_DOUBLE_EQ(a->inter_arrival_us.max, 20'000.0);
  EXPECT_EQ(a->derived, 0u);
  // A topic whose samples are their own origin: end to end equals the hop latency.
  EXPECT_DOUBLE_EQ(a->e2e_us.p50, a->hop_us.p50);
}

TEST(Collector, GapsAreCountedPerWriterAcrossItsKeys) {
  // One writer (the simulator) publishes the encoders of three robots: its sequence numbers run
  // across the keys, so no key sees consecutive numbers, and yet nothing is lost.
  Collector c;
  std::uint64_t seq = 0;
  for (int tick = 0; tick < 10; ++tick) {
    for (int robot = 1; robot <= 3; ++robot) {
      ++seq;
      if (tick == 5 && robot == 2) continue;  // one sample lost
      c.add("coop/ugv/encoders", stamp("sim", std::to_string(robot), seq, tick * 10'000'000,
                                       tick * 10'000'000 + 100'000));
    }
  }
  const Report r = c.report();
  const TopicFigures* t = r.find("coop/ugv/encoders");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->streams.size(), 3u);
  ASSERT_EQ(t->writers.size(), 1u);
  EXPECT_EQ(t->writers[0].samples, 29u);
  EXPECT_EQ(t->lost, 1u);
}

TEST(Collector, StaleOwnOriginIsReported) {
  Collector c;
  for (std::uint64_t i = 1; i <= 4; ++i) {
    SampleStamp s = stamp("sim", "", i, static_cast<std::int64_t>(i) * 1000, i * 1000 + 10);
    s.origin_ns = 1000;  // the first sample's stamp, never cleared
    s.origin_seq = 1;
    c.add("coop/uav/camera", s);
  }
  const Report r = c.report();
  const TopicFigures* t = r.find("coop/uav/camera");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->stale_origin, 3u);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("stale"), std::string::npos);
}

TEST(Collector, EndToEndFromTheOriginStamp) {
  Collector c;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    const std::int64_t camera_ns = static_cast<std::int64_t>(i) * 33'000'000;
    SampleStamp s = stamp("controller", "", i, camera_ns + 4'000'000, camera_ns + 4'100'000);
    s.origin_ns = camera_ns;
    s.origin_sender = "sim";
    s.origin_seq = 100 + i;
    c.add("coop/uav/velocity_cmd", s);
  }
  // A stale command: its own origin, left out of the end-to-end figures.
  c.add("coop/uav/velocity_cmd", stamp("controller", "", 6, 1, 2));
  const Report r = c.report();
  const TopicFigures* t = r.find("coop/uav/velocity_cmd");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->derived, 5u);
  EXPECT_EQ(t->origin_sender, "sim");
  EXPECT_DOUBLE_EQ(t->e2e_us.p50, 4100.0);
  EXPECT_DOUBLE_EQ(t->e2e_us.max, 4100.0);
  EXPECT_DOUBLE_EQ(t->age_at_publication_us.p50, 4000.0);
  EXPECT_DOUBLE_EQ(t->hop_us.p50, 100.0);
}

TEST(Report, TableAndJsonNameEveryTopicAndTheChain) {
  Collector c;
  c.add("coop/uav/camera", stamp("sim", "", 1, 1000, 2000));
  SampleStamp e = stamp("localizer", "", 1, 5000, 6000);
  e.origin_ns = 1000;
  e.origin_sender = "sim";
  e.origin_seq = 1;
  c.add("coop/localizer/estimates", e);
  c.add("coop/status", stamp("uav \"1\"", "uav", 1, 1000, 3000));
  Report r = c.report();
  r.source = "run.mcap";
  r.mode = "recording";
  const std::string table = format_table(r);
  EXPECT_NE(table.find("coop/uav/camera"), std::string::npos);
  EXPECT_NE(table.find("control chain"), std::string::npos);
  EXPECT_NE(table.find("coop/localizer/estimates"), std::string::npos);
  const std::string json = to_json(r);
  EXPECT_NE(json.find("\"chain\""), std::string::npos);
  EXPECT_NE(json.find("\"topic\": \"coop/status\""), std::string::npos);
  EXPECT_NE(json.find("uav \\\"1\\\""), std::string::npos);  // escaped
  EXPECT_EQ(json_number(NAN), "null");
}

TEST(Collector, FirstDerivedSampleOfEachOriginPerKey) {
  Collector c;
  // A 100 Hz writer re-sends a command derived from camera frame 7 three times per robot, then
  // acts on frame 8: only the first sample per (origin, robot) counts in e2e_first_us.
  const auto derived = [](const std::string& key, std::uint64_t seq, std::uint64_t frame,
                          std::int64_t origin_ns, std::int64_t received_ns) {
    SampleStamp s = stamp("ugv", key, seq, received_ns - 100, received_ns);
    s.origin_sender = "sim";
    s.origin_seq = frame;
    s.origin_ns = origin_ns;
    return s;
  };
  std::uint64_t seq = 0;
  for (const std::string key : {"1", "2"}) {
    for (int k = 0; k < 3; ++k) {
      c.add("coop/ugv/wheel_cmd", derived(key, ++seq, 7, 1'000'000, 2'000'000 + k * 10'000'000));
    }
    c.add("coop/ugv/wheel_cmd", derived(key, ++seq, 8, 33'000'000, 33'500'000));
  }
  const Report report = c.report();  // find() points into it
  const TopicFigures* f = report.find("coop/ugv/wheel_cmd");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->derived, 8U);
  EXPECT_EQ(f->e2e_first_us.count, 4U);           // frames 7 and 8, robots 1 and 2
  EXPECT_DOUBLE_EQ(f->e2e_first_us.max, 1000.0);  // the first re-send of frame 7 after 1 ms
  EXPECT_DOUBLE_EQ(f->e2e_first_us.min, 500.0);
  EXPECT_DOUBLE_EQ(f->e2e_us.max, 21000.0);  // the re-sends are in the plain end to end
}

}  // namespace
}  // namespace coop::coopctl::latency

namespace coop::coopctl::bench {
namespace {

const char* kLine =
    "[29587] 2.000  vm:29586 size 256 mean 67.019us min 35.652us 50% 68.199us 90% 81.625us 99% "
    "182.971us max 182.971us cnt 100";

TEST(Ddsperf, ParsesALatencyLine) {
  const auto s = parse_ddsperf_line(kLine);
  ASSERT_TRUE(s.has_value());
  EXPECT_DOUBLE_EQ(s->time_s, 2.0);
  EXPECT_EQ(s->size, 256u);
  EXPECT_DOUBLE_EQ(s->p50_us, 68.199);
  EXPECT_DOUBLE_EQ(s->p99_us, 182.971);
  EXPECT_DOUBLE_EQ(s->min_us, 35.652);
  EXPECT_EQ(s->count, 100u);
  const auto ms = parse_ddsperf_line(
      "[1] 1.000  vm:2 size 12 mean 1.5ms min 900ns 50% 1ms 90% 2ms 99% 3ms max 4ms cnt 7");
  ASSERT_TRUE(ms.has_value());
  EXPECT_DOUBLE_EQ(ms->p50_us, 1000.0);
  EXPECT_DOUBLE_EQ(ms->min_us, 0.9);
}

TEST(Ddsperf, IgnoresOtherLines) {
  EXPECT_FALSE(parse_ddsperf_line("[29587] participant vm:29586: new").has_value());
  EXPECT_FALSE(parse_ddsperf_line("[29587] 1.000  rss:7.3MB vcsw:246 ivcsw:16 ddsperf:0%+1%"));
  EXPECT_FALSE(parse_ddsperf_line("").has_value());
  EXPECT_FALSE(parse_ddsperf_line("[1] 1.000 vm:2 size 256 mean xus min 1us 50% 1us 90% 1us 99% "
                                  "1us max 1us cnt 1")
                   .has_value());
}

TEST(Ddsperf, AggregatesSecondsWeightedByCount) {
  const std::string text =
      "ddsperf: selected interface \"lo\"\n"
      "[1] 1.000  vm:2 size 256 mean 90us min 10us 50% 90us 90% 95us 99% 900us max 5000us cnt 50\n"
      "[1] 1.000  rss:7.3MB\n"
      "[1] 2.000  vm:2 size 256 mean 20us min 12us 50% 20us 90% 30us 99% 40us max 50us cnt 300\n"
      "[1] 3.000  vm:2 size 256 mean 30us min 11us 50% 30us 90% 40us 99% 100us max 60us cnt 100\n";
  const auto lines = parse_ddsperf_output(text);
  ASSERT_EQ(lines.size(), 3u);
  const latency::Distribution d = aggregate_ddsperf(lines, 1);  // the first second left out
  EXPECT_EQ(d.count, 400u);
  EXPECT_DOUBLE_EQ(d.p50, (300 * 20.0 + 100 * 30.0) / 400);
  EXPECT_DOUBLE_EQ(d.p99, (300 * 40.0 + 100 * 100.0) / 400);
  EXPECT_DOUBLE_EQ(d.min, 11.0);
  EXPECT_DOUBLE_EQ(d.max, 60.0);
  EXPECT_EQ(aggregate_ddsperf(lines, 3).count, 0u);
  const latency::Distribution one_way = halve(d);
  EXPECT_DOUBLE_EQ(one_way.p50, d.p50 / 2);
}

TEST(Bench, RatiosToTheBareProbe) {
  std::vector<Result> results(2);
  results[0].impl = "fastdds_bare";
  results[1].impl = "coop";
  for (Result& r : results) {
    r.qos = "best_effort";
    r.rate_hz = 100;
    r.ok = true;
    r.sent = r.received = 10;
  }
  results[0].one_way_us.p50 = 20;
  results[0].one_way_us.p99 = 100;
  results[1].one_way_us.p50 = 30;
  results[1].one_way_us.p99 = 100;
  const Result* bare = find_result(results, "fastdds_bare", "best_effort", 100);
  ASSERT_NE(bare, nullptr);
  EXPECT_DOUBLE_EQ(ratio(results[1].one_way_us.p50, bare->one_way_us.p50), 1.5);
  EXPECT_TRUE(std::isnan(ratio(1.0, 0.0)));
  EXPECT_EQ(find_result(results, "fastdds_bare", "reliable", 100), nullptr);
  Conditions c;
  c.payload_bytes = 256;
  const std::string table = format_table(results, c);
  EXPECT_NE(table.find("1.50"), std::string::npos);
  const std::string json = to_json(results, c);
  EXPECT_NE(json.find("\"ratio_to_bare_p50\": 1.5"), std::string::npos);
}

Result row(const char* impl, int hops, double p50, double p99) {
  Result r;
  r.impl = impl;
  r.qos = "best_effort";
  r.rate_hz = 100;
  r.hops = hops;
  r.ok = true;
  r.sent = 10;
  r.received = 9;
  r.one_way_us.count = 9;
  r.one_way_us.p50 = p50;
  r.one_way_us.p99 = p99;
  r.one_way_us.max = 2 * p99;
  return r;
}

TEST(BenchArrivals, KeepsTheFirstReturnOfEachMeasuredSample) {
  Arrivals a;
  a.echo(1, 5000);  // before arming: counted as a return, not measured
  a.arm(10, 3);
  a.sent(10, 1000);
  a.sent(11, 2000);  // 12 is never sent
  a.echo(10, 1500);
  a.echo(10, 9000);    // a duplicate
  a.arrived(11, 700);  // a chain's sink: the latency from the stamp
  a.arrived(12, 300);  // not sent
  a.echo(13, 4000);    // outside the armed range
  a.arrived(9, 100);   // before it
  EXPECT_EQ(a.returns(), 7u);
  const std::vector<double> us = a.figures_us();
  ASSERT_EQ(us.size(), 2u);
  EXPECT_DOUBLE_EQ(us[0], 0.5);
  EXPECT_DOUBLE_EQ(us[1], 0.7);
  a.arm(20, 1);  // re-arming forgets the previous measurement
  EXPECT_TRUE(a.figures_us().empty());
}

TEST(BenchStamp, SurvivesTheSecondsFieldWithinTwoNanoseconds) {
  const std::int64_t hundred_days_ns = 100LL * 86400 * 1'000'000'000LL;
  for (std::int64_t t :
       {std::int64_t{1}, std::int64_t{123'456'789}, hundred_days_ns + 987'654'321}) {
    EXPECT_LE(std::llabs(stamp_from_s(stamp_to_s(t)) - t), 2) << t;
  }
  // A latency is a difference of two stamps: 250 us stays 250 us at 100 days of uptime.
  const std::int64_t t0 = hundred_days_ns + 1;
  EXPECT_NEAR(
      static_cast<double>(stamp_from_s(stamp_to_s(t0 + 250'000)) - stamp_from_s(stamp_to_s(t0))),
      250'000.0, 4.0);
}

TEST(Bench, ChainRowsAreASectionOfTheirOwnWithRatiosToTheBareChain) {
  const std::vector<Result> results = {row("fastdds_bare", 1, 20, 100), row("coop", 1, 25, 100),
                                       row("fastdds_bare", kChainHops, 200, 400),
                                       row("coop", kChainHops, 300, 200)};
  const Result* bare_chain = find_result(results, "fastdds_bare", "best_effort", 100, kChainHops);
  ASSERT_NE(bare_chain, nullptr);
  EXPECT_DOUBLE_EQ(bare_chain->one_way_us.p50, 200.0);
  EXPECT_DOUBLE_EQ(find_result(results, "fastdds_bare", "best_effort", 100)->one_way_us.p50, 20.0);
  Conditions c;
  c.payload_bytes = 256;

  const std::string table = format_table(results, c);
  const auto section = table.find("chain (4 hops)");
  ASSERT_NE(section, std::string::npos) << table;
  EXPECT_NE(table.find("3 relay processes"), std::string::npos) << table;
  const auto one_hop_ratio = table.find("1.25");  // coop / bare, one hop
  ASSERT_NE(one_hop_ratio, std::string::npos) << table;
  EXPECT_LT(one_hop_ratio, section) << table;
  // The chain's coop row: p50 300 / 200 and p99 200 / 400, against the bare chain, not the hop.
  const auto chain_row = table.find("300.0", section);
  ASSERT_NE(chain_row, std::string::npos) << table;
  const std::string line = table.substr(chain_row, table.find('\n', chain_row) - chain_row);
  EXPECT_NE(line.find("1.50"), std::string::npos) << line;
  EXPECT_NE(line.find("0.50"), std::string::npos) << line;
  EXPECT_NE(table.find("       9      1 |", section), std::string::npos) << table;  // lost

  const std::string json = to_json(results, c);
  const auto chain = json.find("\"chain\": [");
  ASSERT_NE(chain, std::string::npos) << json;
  EXPECT_LT(json.find("\"results\": ["), chain);
  EXPECT_LT(json.find("\"ratio_to_bare_p50\": 1.25"), chain) << json;
  EXPECT_EQ(json.find("\"hops\""), json.find("\"hops\": 4", chain)) << json;  // chain rows only
  EXPECT_NE(json.find("\"ratio_to_bare_p50\": 1.5, \"ratio_to_bare_p99\": 0.5", chain),
            std::string::npos)
      << json;
  EXPECT_EQ(json.find("\"rtt_us\"", chain), std::string::npos) << json;  // no round trip there
}

TEST(Bench, WithoutChainRowsThereIsNoChainSection) {
  const std::vector<Result> results = {row("fastdds_bare", 1, 20, 100), row("coop", 1, 25, 100)};
  Conditions c;
  EXPECT_EQ(format_table(results, c).find("chain ("), std::string::npos);
  EXPECT_NE(to_json(results, c).find("\"chain\": []"), std::string::npos) << to_json(results, c);
}

TEST(Bench, AChainLeftOutIsReportedNotMeasured) {
  std::vector<Result> results = {row("fastdds_bare", 1, 20, 100),
                                 row("coop", kChainHops, 300, 200)};
  results[1].ok = false;
  results[1].note = "--no-chain";
  Conditions c;
  const std::string table = format_table(results, c);
  const auto section = table.find("chain (4 hops)");
  ASSERT_NE(section, std::string::npos) << table;
  EXPECT_NE(table.find("not measured: --no-chain", section), std::string::npos) << table;
  const std::string json = to_json(results, c);
  EXPECT_NE(json.find("\"ok\": false", json.find("\"chain\": [")), std::string::npos) << json;
  EXPECT_NE(json.find("\"ratio_to_bare_p50\": null"), std::string::npos) << json;
}

}  // namespace
}  // namespace coop::coopctl::bench
