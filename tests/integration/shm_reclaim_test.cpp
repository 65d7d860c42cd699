// Processes killed with -9 leave Fast DDS shared-memory files behind; a coop process reuses the
// participant ids of dead processes, least recently used first, with the port files they left
// (core/dds/include/coop/dds/shm_reclaim.hpp). A campaign of more kills
// than a domain has participant ids (120) against a live peer: /dev/shm stays bounded, every
// restart claims an id and exchanges samples with the peer in both directions, including those
// that reuse an id.
#include <unistd.h>

#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

/// The key=value pairs of the campaign's RESULT line.
std::map<std::string, long long> result(const std::string& out) {
  std::map<std::string, long long> r;
  const auto at = out.find("RESULT ");
  if (at == std::string::npos) return r;
  std::istringstream in(out.substr(at + 7, out.find('\n', at) - at - 7));
  for (std::string kv; in >> kv;) {
    const auto eq = kv.find('=');
    if (eq != std::string::npos) r[kv.substr(0, eq)] = std::stoll(kv.substr(eq + 1));
  }
  return r;
}

TEST(ShmReclaim, HundredsOfKillsKeepDevShmBoundedAndTheRestartedProcessReachable) {
  if (::geteuid() != 0) {
    GTEST_SKIP() << "needs root for a private /dev/shm (mount namespace)";
  }
  constexpr int kKills = 130;  // more than the 120 participant ids of a domain
  Process campaign({bin("tests/integration/shm_kill_campaign"), "--kills", std::to_string(kKills),
                    "--domain", std::to_string(unique_domain()), "--timeout", "15",
                    "--private-shm"});
  const auto rc = campaign.wait(120s);
  const std::string out = campaign.stdout_text() + campaign.stderr_text();
  ASSERT_TRUE(rc.has_value()) << "campaign still running after 120 s\n" << out;
  auto r = result(out);
  ASSERT_EQ(r["kills"], kKills) << out;
  // At most one start of the 130 not reachable within 15 s, and the last one reachable. A start on
  // a reused id is now and then late until the peer regenerates its stale handle of that id's port
  // (measured with 300 kills: 1 and 3 late starts, README fault section). Two fresh-clone suite
  // runs on 2026-12-13 had one such start each (starts 123 and 128, on reused ids).
  EXPECT_LE(r["unreachable"], 1) << out;
  EXPECT_EQ(*rc, r["unreachable"] > 0 ? 1 : 0)
      << "the campaign fails on an unreachable start only\n"
      << out;
  EXPECT_EQ(r["no_id"], 0) << "a start found no free participant id\n" << out;
  EXPECT_EQ(r["last_reachable"], 1) << out;
  EXPECT_GT(r["reused"], 0) << "ids must have been reclaimed to be reused\n" << out;
  // Bounded by the ids, not by the kills: each of the domain's 120 ids keeps its two ports
  // (3 files, ~63 kB each with coop_shm's 1024-descriptor port queue) for its next owner; a killed
  // process's segment (~550 kB) goes when the peer drops it, a few seconds after the death (so some
  // recent ones are left at any time: up to 25 in the measurements on an idle machine, more when
  // the whole test suite loads it and the peer drops them later; one run of it failed the earlier
  // bound of 40). 64 of them is still well under the ~80 MB that 130 kills would leave if
  // nothing were ever removed. Without the reclaim
  // (COOP_SHM_RECLAIM=0) the ids run out after 119 starts: the later starts claim none, and most of
  // those are unreachable (measured: README fault section).
  constexpr long long kPortFiles = 120 * 2 * 3;
  constexpr long long kPortBytes = 120 * 2 * 63 * 1024;
  constexpr long long kRecentSegments = 64;
  EXPECT_LE(r["files_max"], r["files_peer"] + kPortFiles + 2 * kRecentSegments) << out;
  EXPECT_LE(r["bytes_max"], r["bytes_peer"] + kPortBytes + kRecentSegments * 560 * 1024) << out;
  EXPECT_LE(r["files_after"], r["files_peer"] + kPortFiles + 2 * kRecentSegments) << out;
  std::printf("%s", campaign.stdout_text().c_str());
}

}  // namespace
}  // namespace coop::testing
