// Parser throughput: generates a synthetic LKJ export in memory (header rows + N
// records, 19 columns, realistic values) and times parse_lkj on it.
// Usage: parser_bench [rows=1000000] [repeats=3] [utf8|gbk] [collect|stream]
//        parser_bench --file PATH [repeats=3] [collect|stream]
//   --file: an export on disk instead (any form: UTF-8 / GBK text, .xls); for an .xls
//           the sheet-to-table conversion (xls_to_table) is also timed on its own.
//   collect: parse_lkj (every row into a RecordRow vector, as the analysis reads it);
//   stream:  parse_lkj_stream into a sink that only touches each row (the ingest path
//            without the store).
#include <iconv.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "bench/count_sink.h"
#include "ingest/lkj_parser.h"
#include "ingest/xls_reader.h"

#include <fstream>
#include <sstream>

namespace {

std::string make_export(long rows) {
  std::string s;
  s.reserve(static_cast<std::size_t>(rows) * 110 + 4096);
  s += "序号,时间,事件,交路号,公里标,距离,信号机,信号类型,信号,速度,限速,工况,手柄级位,管压,"
       "缸压,均缸1,均缸2,转速/电流,其他\n";
  s += ",,客货/本补,,,,,,,,,,,,,,,,\"货本,车次：3501\"\n,,司机号,,,,,,,,,,,,,,,,2034\n"
       ",,总重,,,,,,,,,,,,,,,,20160吨\n,,开车日期,,,,,,,,,,,,,,,,2016-12-14\n";
  static const char* kEvents[] = {"速度变化", "管压变化", "过信号机", "机车工况变化", "定量记录"};
  static const char* kStates[] = {"非前牵", "零前", "非前制"};
  char buf[256];
  long t = 8 * 3600, km = 353200, dist = 1400;
  for (long i = 0; i < rows; ++i) {
    if (i % 3 == 0) ++t;
    km += 7;
    dist = dist > 7 ? dist - 7 : 1400;
    const int speed = static_cast<int>(i % 80);
    const int pipe = 600 - static_cast<int>(i % 6) * 10;
    const int n = std::snprintf(
        buf, sizeof buf,
        "%ld,%02ld:%02ld:%02ld,%s,12,%ld,%ld,%ld,通过,绿灯,%d,80,%s,%d,%d,%d,%d,600,%d,%s\n", i + 1,
        (t / 3600) % 24, (t / 60) % 60, t % 60, kEvents[i % 5], km, dist, 1200 + i / 200, speed,
        kStates[i % 3], static_cast<int>(i % 100), pipe, (600 - pipe) * 2, pipe - 10,
        static_cast<int>(i % 900), i % 50 == 0 ? "\"限速45,K356+100\"" : "");
    s.append(buf, static_cast<std::size_t>(n));
  }
  return s;
}

using ltd::bench::CountSink;

}  // namespace

int main(int argc, char** argv) {
  const bool from_file = argc > 2 && std::string(argv[1]) == "--file";
  if (from_file) {  // shift: parser_bench --file PATH [repeats] [collect|stream]
    argv += 1;
    argc -= 1;
  }
  const long rows = argc > 1 && !from_file ? std::atol(argv[1]) : 1'000'000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  const bool gbk = !from_file && argc > 3 && std::string(argv[3]) == "gbk";
  const bool stream = argc > (from_file ? 3 : 4) &&
                      std::string(argv[from_file ? 3 : 4]) == "stream";
  std::string data;
  if (from_file) {
    std::ifstream in(argv[1], std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    data = ss.str();
    if (ltd::ingest::is_xls(data)) {
      const std::clock_t c0 = std::clock();
      const std::string table = ltd::ingest::xls_to_table(data, argv[1]);
      std::printf("xls_to_table: cpu %.3f s -> %.1f MB of text\n",
                  static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC, table.size() / 1e6);
    }
  } else {
    data = make_export(rows);
  }
  if (gbk) {  // convert with glibc iconv, as a GBK export would arrive
    iconv_t cd = iconv_open("GB18030", "UTF-8");
    std::string conv(data.size() * 2, '\0');
    char* src = data.data();
    std::size_t src_left = data.size(), dst_left = conv.size();
    char* dst = conv.data();
    iconv(cd, &src, &src_left, &dst, &dst_left);
    iconv_close(cd);
    conv.resize(conv.size() - dst_left);
    data.swap(conv);
  }
  if (from_file)
    std::printf("input: %s, %.1f MB (%s)\n", argv[1], data.size() / 1e6,
                stream ? "stream" : "collect");
  else
    std::printf("input: %ld rows, %.1f MB (%s, %s)\n", rows, data.size() / 1e6,
                gbk ? "gb18030" : "utf-8", stream ? "stream" : "collect");
  double best = 1e30;
  std::size_t parsed = 0;
  for (int r = 0; r < repeats; ++r) {
    // CPU time of this process: the machine is shared, wall time includes waiting.
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    CountSink sink;
    const ltd::ingest::ParsedFile f =
        stream ? ltd::ingest::parse_lkj_stream(data, {}, sink) : ltd::ingest::parse_lkj(data);
    const double s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    parsed = stream ? sink.rows : f.rows.size();
    if (s < best) best = s;
    std::printf("run %d: cpu %.3f s (wall %.3f s)  %.2f M rows/s  %.0f MB/s (cpu)\n", r + 1, s,
                wall, parsed / s / 1e6, data.size() / s / 1e6);
  }
  std::printf("best: cpu %.3f s  %.2f M rows/s (%zu rows)\n", best, parsed / best / 1e6, parsed);
  return from_file || parsed == static_cast<std::size_t>(rows) ? 0 : 1;
}
