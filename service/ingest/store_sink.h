#pragma once
// The row sink that streams a parsed file into the store (the parser's RowSink,
// ingest/row_view.h), inside the caller's transaction:
//   begin: the trip id (max + 1; the files and trips rows go in at the end, when
//          the km unit, start/end and row count are known), the prepared
//          statements;
//   row:   the pipeline's checks (clock back-steps), km post to metres, then into
//          a chunk-row slot buffer bound to one multi-row INSERT when full;
//   end:   the tail, the files and trips rows, and the foreign-key check of
//          everything written (the caller runs it under ForeignKeysOff).
// km unit "auto" (§7 of lkj-format.md) depends on every value; the sink guesses
// it from the first km value (a decimal below 10 000 -> km) and end() throws
// KmUnitRedo when the final decision differs, so the caller rolls back and
// parses again with the decided unit forced: same stored content, paid only by
// files whose first km post misleads. Internal to service/ingest/.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ingest/lkj_parser.h"
#include "ingest/row_view.h"
#include "service/ingest/ingest_files.h"
#include "service/ingest/ingest_sql.h"
#include "service/store/sha256.h"
#include "service/store/sqlite.h"

namespace ltd::ingest {

// Thrown by StoreSink::end: parse again with the km unit forced to `unit`.
struct KmUnitRedo {
  std::string unit;
};

// Thrown by StoreSink::end when the parsed file is a copy of a stored trip: the
// caller rolls the parse back and stores the file as a copy.
struct Copy {
  SameTrip same;
  FileFacts facts;
};

class StoreSink final : public RowSink {
 public:
  // `name` and `sha` must outlive the sink. `rows_in_metres`: the rows' km posts
  // are metres already (a parsed file), no unit to guess.
  StoreSink(store::Connection& db, const std::string& name, const std::string& sha,
            std::int64_t size, bool rows_in_metres);

  void begin(const ParsedFile& f) override;
  void row(const RowView& v) override;
  // Throws ParseError (the file's fault), KmUnitRedo, Copy or SqliteError.
  void end(const ParsedFile& f) override;

  // The ingested file, after end().
  IngestResult result() const;
  // Seconds spent in the records INSERTs so far (IngestTimings).
  double insert_s() const { return insert_s_; }

 private:
  struct Slot {
    RowView v;           // text views into the input, or into `text`
    std::int64_t seq = 0;
    std::string text;    // copies of per-row scratch views
    std::string extra;   // JSON of the unknown columns when has_extra
    bool has_extra = false;
  };

  static std::int64_t col_no(std::size_t c) {
    return c == std::string::npos ? 0 : static_cast<std::int64_t>(c) + 1;
  }
  std::string col_name(std::size_t c, const char* fallback) const {
    return c < cols_.size() ? cols_[c] : std::string(fallback);
  }

  // Binds one record at parameters b+1 .. b+27; text without copying (SQLITE_STATIC:
  // the slot outlives the step).
  void bind_slot(sqlite3_stmt* st, int b, const Slot& s) const;
  // The slot's values into the canonical content hash, exactly as bind_slot binds
  // them (empty text = NULL; kRecordFields order, service/store/trip_identity.h).
  void hash_slot(const Slot& s);
  // The header as kInsertTrip binds it (kHeaderFields order).
  void hash_header(const analysis::TripHeader& t);
  // One row alone; a CHECK refusal becomes the ParseError of its line and column.
  void insert_one(const Slot& s);
  // The full slot buffer as one multi-row INSERT.
  void flush_chunk();

  store::Connection& db_;
  const std::string& name_;
  const std::string& sha_;
  std::int64_t size_;
  bool rows_in_metres_;
  std::vector<std::string> cols_;
  std::size_t time_col_ = std::string::npos;
  std::string km_unit_;  // "m" | "km" in use; "" until decided or guessed
  bool guessed_ = false;
  std::int64_t file_id_ = 0, trip_id_ = 0, rows_ = 0;
  std::vector<ParseWarning> warnings_;
  std::int64_t warning_count_ = 0;
  std::int64_t start_ms_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t end_ms_ = std::numeric_limits<std::int64_t>::min();
  bool have_prev_ = false;
  std::int64_t prev_ms_ = 0, prev_line_ = 0;
  std::optional<store::Statement> one_, many_;
  std::size_t chunk_ = chunk_rows(db_);
  std::vector<Slot> slots_ = std::vector<Slot>(chunk_);
  std::size_t fill_ = 0;
  double insert_s_ = 0;
  store::TripContentHash hash_;
};

}  // namespace ltd::ingest
