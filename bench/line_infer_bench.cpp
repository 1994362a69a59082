// Line-profile inference time (docs/line-infer.md "Cost"): the records of a
// generated fleet (`ltdscore generate ... --out DIR`), parsed once, their
// trains built from the header (equivalent consist, as `line infer` does),
// then analysis::infer_line timed over N trips (the fleet's trips repeated
// when it has fewer; repeats are trips like any other to the estimator).
//
//   ./build/bench/line_infer_bench --fleet DIR [--trips 50] [--runs 3] [--threads 2]
//
// The size (50 trips of ~1,500 rows): a fleet on bench/lines/infer-long.json
// (160 km, 2 x HXD1 + 210 C80, ~1,700 rows per trip):
//   ltdscore generate --line bench/lines/infer-long.json --drivers 5 --trips 10 --out DIR
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "engine/analysis/line_infer.h"
#include "engine/analysis/train_class.h"
#include "engine/catalogue.h"
#include "engine/consist.h"
#include "ingest/lkj_parser.h"

namespace fs = std::filesystem;
using namespace ltd;

static double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int main(int argc, char** argv) {
  std::string fleet;
  int trips = 50, runs = 3, threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--fleet") fleet = argv[i + 1];
    else if (a == "--trips") trips = std::atoi(argv[i + 1]);
    else if (a == "--runs") runs = std::atoi(argv[i + 1]);
    else if (a == "--threads") threads = std::atoi(argv[i + 1]);
  }
  if (fleet.empty() || trips < 2 || runs < 1 || threads < 1) {
    std::fprintf(stderr,
                 "usage: line_infer_bench --fleet DIR [--trips N>=2] [--runs R] [--threads T]\n");
    return 2;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fleet))
    if (!e.path().string().ends_with(".json")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "no records in %s\n", fleet.c_str());
    return 3;
  }
  std::vector<ingest::ParsedFile> parsed;
  std::vector<std::unique_ptr<engine::TrainSetup>> trains;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    ingest::ParseOptions po;
    po.file_name = f.filename().string();
    parsed.push_back(ingest::parse_lkj(ss.str(), po));
    trains.push_back(std::make_unique<engine::TrainSetup>());
    trains.back()->consist = engine::equivalent_consist(
        analysis::header_facts(parsed.back().header), engine::Catalogue::builtin());
  }
  std::vector<analysis::InferTrip> in;
  std::size_t rows = 0;
  for (int i = 0; i < trips; ++i) {
    const std::size_t k = static_cast<std::size_t>(i) % parsed.size();
    in.push_back({std::to_string(i), &parsed[k].header, parsed[k].rows, trains[k].get()});
    rows += parsed[k].rows.size();
  }
  std::printf("%d trips (%zu distinct records), %zu rows (%.0f per trip)\n", trips, parsed.size(),
              rows, static_cast<double>(rows) / trips);
  for (int r = 0; r < runs; ++r) {
    const double c0 = cpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    analysis::LineInferOptions o;
    o.threads = threads;
    const analysis::InferredLine l = analysis::infer_line(in, o);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_s() - c0;
    std::string load;
    std::ifstream la("/proc/loadavg");
    std::getline(la, load);
    std::printf("run %d: %.2f s wall, %.2f s CPU (%d threads), %d trips used, %zu sections, "
                "%d windows; loadavg %s\n",
                r + 1, wall, cpu, threads, l.trips_used, l.sections.size(), l.windows, load.c_str());
  }
  return 0;
}
