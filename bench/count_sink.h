#pragma once
// A RowSink that counts rows and folds a few fields so the work is not optimised
// away: the ingest path without the store (parser_bench, binary_bench).
#include <cstddef>

#include "ingest/lkj_parser.h"

namespace ltd::bench {

struct CountSink final : ltd::ingest::RowSink {
  std::size_t rows = 0;
  double sum = 0;
  void begin(const ltd::ingest::ParsedFile&) override {}
  void row(const ltd::ingest::RowView& r) override {
    ++rows;
    sum += static_cast<double>(r.time_ms) + r.speed_kmh.value_or(0) +
           static_cast<double>(r.event_name.size());
  }
  void end(const ltd::ingest::ParsedFile&) override {}
};

}  // namespace ltd::bench
