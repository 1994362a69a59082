// Binary record decode throughput against the text parser on the same trip: the
// on-board record (decode_lkj_binary_stream) and its CSV export (parse_lkj_stream),
// each into a sink that only touches every row (the ingest path without the store).
// Usage: binary_bench [binary=../shared/data/real-lkj/1906_23501_2118982_001.0604]
//                     [csv=../shared/data/real-lkj/1906_23501_2118982_001.csv] [seconds=2]
// Run from the repository root. Prints records/s, rows/s and MB/s of each, the
// ratio of rows/s, and the load average.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "bench/count_sink.h"
#include "ingest/lkj_binary.h"
#include "ingest/lkj_parser.h"

namespace {

using ltd::bench::CountSink;

std::string read_file(const char* path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "binary_bench: cannot read %s\n", path);
    std::exit(2);
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Figures {
  double seconds = 0;
  long runs = 0;
  std::size_t rows = 0;
  double sum = 0;
};

template <class F>
Figures time_it(double budget_s, F&& once) {
  using Clock = std::chrono::steady_clock;
  Figures f;
  const auto t0 = Clock::now();
  do {
    CountSink sink;
    once(sink);
    f.rows = sink.rows;
    f.sum += sink.sum;
    ++f.runs;
    f.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (f.seconds < budget_s);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const char* bin_path = argc > 1 ? argv[1] : "../shared/data/real-lkj/1906_23501_2118982_001.0604";
  const char* csv_path = argc > 2 ? argv[2] : "../shared/data/real-lkj/1906_23501_2118982_001.csv";
  const double budget = argc > 3 ? std::atof(argv[3]) : 2.0;
  const std::string bin = read_file(bin_path), csv = read_file(csv_path);
  ltd::ingest::ParseOptions po;
  ltd::ingest::BinaryStats stats;
  const Figures b = time_it(budget, [&](CountSink& sink) {
    ltd::ingest::decode_lkj_binary_stream(bin, po, sink, &stats);
  });
  const Figures t = time_it(budget, [&](CountSink& sink) {
    ltd::ingest::parse_lkj_stream(csv, po, sink);
  });
  const double b_per = b.seconds / static_cast<double>(b.runs);
  const double t_per = t.seconds / static_cast<double>(t.runs);
  std::printf("binary: %zu bytes, %lld records -> %zu rows; %ld runs, %.1f us/run\n", bin.size(),
              static_cast<long long>(stats.records), b.rows, b.runs, b_per * 1e6);
  std::printf("  %.2f M records/s, %.2f M rows/s, %.1f MB/s\n",
              static_cast<double>(stats.records) / b_per / 1e6,
              static_cast<double>(b.rows) / b_per / 1e6, static_cast<double>(bin.size()) / b_per / 1e6);
  std::printf("text:   %zu bytes -> %zu rows; %ld runs, %.1f us/run\n", csv.size(), t.rows, t.runs,
              t_per * 1e6);
  std::printf("  %.2f M rows/s, %.1f MB/s\n", static_cast<double>(t.rows) / t_per / 1e6,
              static_cast<double>(csv.size()) / t_per / 1e6);
  std::printf("binary / text rows/s: %.1fx\n",
              (static_cast<double>(b.rows) / b_per) / (static_cast<double>(t.rows) / t_per));
  std::ifstream la("/proc/loadavg");
  std::string load;
  std::getline(la, load);
  std::printf("load average: %s\n", load.c_str());
  return b.sum + t.sum > 0 ? 0 : 1;
}
