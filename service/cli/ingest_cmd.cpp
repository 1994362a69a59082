// `ltdscore ingest PATH... --db DB [--json] [--encoding E] [--km-unit U]`:
// append LKJ export files (or directory trees of them) to the event store.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "service/cli/command.h"
#include "service/ingest/ingest_files.h"
#include "service/ingest/input_walk.h"

namespace {

struct Opts {
  std::vector<std::string> paths;
  std::string db;
  std::string encoding = "auto";
  std::string km_unit = "auto";
  bool json = false;
  bool quiet = false;
  std::uint64_t max_file_mb = 1024;
};

// "\tduplicate of trip N (same bytes | same content | same trip)".
std::string duplicate_note(const ltd::ingest::IngestResult& r) {
  const std::string why = r.duplicate_of == "file"    ? "same bytes"
                          : r.copy_rule == "content" ? "same content"
                                                     : "same trip";
  return "\tduplicate of trip " + std::to_string(r.trip_id.value_or(0)) + " (" + why + ")";
}

int run(const Opts& o) {
  using namespace ltd::ingest;
  std::vector<std::filesystem::path> files = expand_inputs(o.paths);
  ltd::store::Store store(o.db);
  IngestOptions io;
  io.encoding = o.encoding;
  io.km_unit = o.km_unit;
  io.max_file_bytes = o.max_file_mb << 20;
  nlohmann::json out_files = nlohmann::json::array();
  std::int64_t n_ing = 0, n_dup = 0, n_rej = 0, rows = 0, warnings = 0, n_same_trip = 0,
               n_binary = 0, n_unknown = 0;
  const bool progress = files.size() > 1 && !o.quiet;
  for (std::size_t i = 0; i < files.size(); ++i) {
    IngestResult r;
    try {
      r = ingest_file(store, files[i], io);
    } catch (const ltd::store::SqliteError& e) {
      // A store failure (disk full, I/O error) is not the file's fault: say which
      // file it was and that its transaction was rolled back; the files before it
      // are stored, the ones after it were not tried.
      std::cerr << "ltdscore ingest: " << files[i].string() << ": store failure: " << e.what()
                << "; nothing of it was stored (" << i << " of " << files.size()
                << " files done, the rest not tried)\n";
      return ltd::cli::kExitFailure;
    }
    switch (r.status) {
      case IngestStatus::kIngested:
        ++n_ing;
        rows += r.rows;
        break;
      case IngestStatus::kDuplicate:
        ++n_dup;
        if (r.duplicate_of == "trip") ++n_same_trip;
        break;
      case IngestStatus::kRejected:
        ++n_rej;
        break;
    }
    if (r.status == IngestStatus::kRejected) std::cerr << r.error << "\n";
    // Accepted but not understood (unknown words kept as written): file:line:column.
    for (const ParseWarning& w : r.warnings)
      std::cerr << "warning: " << r.path << ":" << w.line << ":" << w.column << ": "
                << (w.field.empty() ? std::string() : w.field + ": ") << w.message << "\n";
    if (r.warning_count > static_cast<std::int64_t>(r.warnings.size()))
      std::cerr << "warning: " << r.path << ": " << r.warning_count - r.warnings.size()
                << " more warnings\n";
    warnings += r.warning_count;
    if (progress)
      std::cerr << "[" << i + 1 << "/" << files.size() << "] " << r.path << ": "
                << to_string(r.status)
                << (r.status == IngestStatus::kRejected ? std::string()
                                                        : " (" + std::to_string(r.rows) + " rows)")
                << "\n";
    nlohmann::json f = {{"path", r.path}, {"status", to_string(r.status)}, {"rows", r.rows}};
    f["trip_id"] = r.trip_id ? nlohmann::json(*r.trip_id) : nlohmann::json(nullptr);
    f["error"] = r.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.error);
    if (!r.sha256.empty()) f["sha256"] = r.sha256;
    f["warning_count"] = r.warning_count;
    f["warnings"] = nlohmann::json::array();
    for (const ParseWarning& w : r.warnings)
      f["warnings"].push_back(
          {{"line", w.line}, {"column", w.column}, {"field", w.field}, {"message", w.message}});
    f["format"] = r.format;
    if (!r.duplicate_of.empty()) {
      f["duplicate_of"] = r.duplicate_of;
      // The trip this file is a copy of (docs/store.md "Trip identity"), and why.
      f["duplicate_of_trip"] = r.trip_id ? nlohmann::json(*r.trip_id) : nlohmann::json(nullptr);
      f["duplicate_rule"] = r.duplicate_of == "file" ? std::string("bytes") : r.copy_rule;
    }
    std::string binary_note;
    if (r.binary && r.status != IngestStatus::kRejected) {
      const BinaryStats& b = *r.binary;
      ++n_binary;
      if (r.status == IngestStatus::kIngested) n_unknown += b.unknown;
      nlohmann::json types = nlohmann::json::object();
      for (const auto& [code, count] : b.unknown_types) types[code] = count;
      f["binary"] = {{"records", b.records},
                     {"rows", b.rows},
                     {"silent", b.silent},
                     {"unknown", b.unknown},
                     {"unknown_types", types}};
      binary_note = "\tbinary: " + std::to_string(b.records) + " records, " +
                    std::to_string(b.silent) + " silent, " + std::to_string(b.unknown) +
                    " unknown";
      for (const auto& [code, count] : b.unknown_types)
        binary_note += " " + code + "x" + std::to_string(count);
    }
    out_files.push_back(std::move(f));
    if (!o.json && r.status != IngestStatus::kRejected)
      std::cout << to_string(r.status) << "\t" << r.path << "\ttrip " << r.trip_id.value_or(0)
                << "\t" << r.rows << " rows"
                << (r.warning_count ? "\t" + std::to_string(r.warning_count) + " warnings" : "")
                << (r.status == IngestStatus::kDuplicate ? duplicate_note(r) : std::string())
                << binary_note << "\n";
  }
  if (o.json) {
    nlohmann::json j = {
        {"files", out_files},
        {"totals",
         {{"ingested", n_ing},
          {"duplicate", n_dup},
          {"duplicate_trip", n_same_trip},
          {"rejected", n_rej},
          {"rows", rows},
          {"warnings", warnings},
          {"binary", n_binary},
          {"unknown_records", n_unknown}}}};
    // Paths come from the file system and need not be UTF-8: a bad byte becomes U+FFFD
    // here (the store keeps the name the same way), so the report is always JSON.
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    std::cout << n_ing << " ingested, " << n_dup << " duplicate (" << n_same_trip
              << " same trip), " << n_rej << " rejected, " << rows << " rows, " << warnings
              << " warnings";
    if (n_binary > 0)
      std::cout << "; " << n_binary << " binary, " << n_unknown << " unknown records kept";
    std::cout << "\n";
  }
  return n_rej > 0 ? ltd::cli::kExitPartial : ltd::cli::kExitOk;
}

ltd::cli::Command reg{
    "ingest", "Append LKJ record export files (or directories of them) to the store",
    [](CLI::App& app) {
      auto o = std::make_shared<Opts>();
      app.add_option("paths", o->paths,
                     "Export files or directories (walked, sorted, hidden "
                     "entries skipped)")
          ->required();
      app.add_option("--db", o->db, "Store file (created if missing)")->required();
      app.add_option("--encoding", o->encoding, "Text encoding of the exports")
          ->check(CLI::IsMember({"auto", "utf-8", "gbk", "gb18030"}));
      app.add_option("--km-unit", o->km_unit, "Unit of the 公里标 column")
          ->check(CLI::IsMember({"auto", "m", "km"}));
      app.add_option("--max-file-mb", o->max_file_mb,
                     "Larger files are rejected unread (1 .. 16384 MiB)")
          ->check(CLI::Range(1, 16384))
          ->capture_default_str();
      app.add_flag("--json", o->json, "JSON report on stdout");
      app.add_flag("-q,--quiet", o->quiet, "No per-file progress on stderr");
      app.footer(
          "Each file is one transaction: a rejected file (reported file:line:column: reason on "
          "stderr) writes nothing and the others go on. Re-ingesting identical content is a "
          "no-op reported as duplicate; another file of a stored trip is kept as a file but "
          "reported as a duplicate of that trip: the same header facts and records whatever the "
          "encoding, line endings, BOM or format, or a binary record and its text export (same "
          "start, end, train, driver). Binary records (magic B0 F0) are "
          "decoded whatever their name. Exit 0 all stored, 1 some rejected, 3 store failure.");
      return [o]() { return run(*o); };
    }};

}  // namespace
