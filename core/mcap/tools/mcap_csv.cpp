// coop_mcap_csv FILE --csv DIR [--topics a,b]: one CSV per recorded topic with named columns
// (see coop/mcap/csv_export.hpp; `coopctl export` does the same). Exit code: 0 done, 1 some
// samples could not be decoded, 2 bad command line or unreadable file.
#include <cinttypes>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>

#include "coop/mcap/csv_export.hpp"

namespace {
void usage() { std::fprintf(stderr, "usage: coop_mcap_csv FILE --csv DIR [--topics a,b]\n"); }
}  // namespace

int main(int argc, char** argv) {
  std::string path;
  std::string dir;
  std::set<std::string> topics;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv" && i + 1 < argc) {
      dir = argv[++i];
    } else if (a == "--topics" && i + 1 < argc) {
      std::stringstream in(argv[++i]);
      for (std::string t; std::getline(in, t, ',');) {
        if (!t.empty()) {
          topics.insert(t);
        }
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (path.empty() && !a.empty() && a[0] != '-') {
      path = a;
    } else {
      usage();
      return 2;
    }
  }
  if (path.empty() || dir.empty()) {
    usage();
    return 2;
  }
  try {
    const coop::mcap::CsvExport r = coop::mcap::export_csv(path, dir, topics);
    for (const std::string& w : r.warnings) {
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    }
    for (const std::string& e : r.errors) {
      std::fprintf(stderr, "error: %s\n", e.c_str());
    }
    for (const auto& f : r.files) {
      std::printf("%s: %" PRIu64 " rows\n", f.path.c_str(), f.rows);
      if (f.undecodable > 0) {
        std::fprintf(stderr, "error: %s: %" PRIu64 " sample(s) not decodable (first: %s)\n",
                     f.path.c_str(), f.undecodable, f.first_failure.c_str());
      }
    }
    return r.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coop_mcap_csv: %s\n", e.what());
    return 2;
  }
}
