#pragma once
// The ingest pipeline: LKJ export files -> append-only event store. It joins
// the parser (ingest/, which knows no store) to the store (service/store/,
// which knows no format); the directory walk is input_walk.h.
//
// One SQLite transaction per file: read bytes, SHA-256, duplicate check,
// parse_lkj, insert files + trips + records, commit. A file that does not parse
// (or whose rows the store's CHECK constraints refuse) writes nothing and is
// reported as rejected with "file:line:column: reason". Store failures (I/O,
// disk full, corruption) are not rejections: they throw.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ingest/lkj_binary.h"
#include "ingest/lkj_parser.h"
#include "service/store/store.h"

namespace ltd::ingest {

struct IngestOptions {
  std::string encoding = "auto";  // passed to ParseOptions
  std::string km_unit = "auto";
  // Larger files are rejected unread (a 1 M-row export is ~150 MB; the store's
  // text values are bound with int sizes). ingest_file only: regular files only.
  std::uint64_t max_file_bytes = std::uint64_t{1} << 30;
};

enum class IngestStatus { kIngested, kDuplicate, kRejected };
std::string_view to_string(IngestStatus s);  // "ingested" | "duplicate" | "rejected"

struct IngestResult {
  std::string path;  // as given
  IngestStatus status = IngestStatus::kRejected;
  std::string sha256;                   // empty when the file could not be read
  std::optional<std::int64_t> file_id;  // set when ingested or duplicate
  std::optional<std::int64_t> trip_id;
  std::int64_t rows = 0;  // records stored for this file (also for a duplicate)
  std::string error;      // rejected: "file:line:column: reason" (binary: "file: byte N (0x..): reason")
  // duplicate: "file" (same bytes as an ingested file) or "trip" (another file of
  // the same trip, docs/store.md "Trip identity"; trip_id / file_id are that trip's).
  std::string duplicate_of;
  // duplicate_of "trip": why it is that trip, "content" (the same canonical header
  // and records) or "same-trip" (a binary record and a text export of one journey).
  std::string copy_rule;
  std::string format = "text";        // "text" | "lkj-binary" (by content, not by name)
  std::optional<BinaryStats> binary;  // lkj-binary: records, silent and unknown records
  // Ingested: what was accepted but not understood (first kMaxWarnings of
  // warning_count), e.g. an unknown handle word: line, column, field, message.
  std::vector<ParseWarning> warnings;
  std::int64_t warning_count = 0;
};

// Timings of the last ingest_bytes call on this thread, in seconds (bench).
struct IngestTimings {
  double hash_s = 0, parse_s = 0, insert_s = 0, commit_s = 0;
};
const IngestTimings& last_ingest_timings();

// Ingests one file. `name` (for messages and files.name) defaults to the path.
IngestResult ingest_file(store::Store& store, const std::filesystem::path& path,
                         const IngestOptions& options = {});
// Ingests bytes already in memory under `name`.
IngestResult ingest_bytes(store::Store& store, std::string_view bytes, const std::string& name,
                          const IngestOptions& options = {});
// Stores an already parsed file (the part after parse_lkj). `bytes_sha256` and
// `size` describe the original content. Throws ParseError for rows the store
// refuses, SqliteError for store failures; nothing is written on throw.
IngestResult store_parsed(store::Store& store, const ParsedFile& parsed, const std::string& name,
                          const std::string& bytes_sha256, std::int64_t size);

// Trip identity (docs/store.md): a binary record and a text export hold the same
// trip when it starts at the same second, ends within this of it, and train number,
// driver id and locomotive number are equal wherever both files give them.
inline constexpr std::int64_t kSameTripEndToleranceMs = 60'000;

// Largest allowed backwards step of the clock between consecutive rows.
inline constexpr std::int64_t kMaxClockBackstepMs = 24LL * 3600 * 1000;

}  // namespace ltd::ingest
