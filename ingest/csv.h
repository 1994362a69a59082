#pragma once
// RFC-4180 style record reader over UTF-8 text with ',' or '\t' separators:
// quoted fields (embedded separators, doubled quotes, newlines), CRLF, surrounding
// whitespace trimmed. Tracks 1-based line numbers. See docs/lkj-format.md.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ltd::ingest {

// Longest accepted record (a physical line, or lines joined by a quoted newline).
inline constexpr std::size_t kMaxRecordBytes = std::size_t{1} << 20;

// Strips ASCII spaces, tabs and CR from both ends.
std::string_view trim_ws(std::string_view s);

// ',' or '\t', whichever occurs more often outside double quotes in `line`; 0 if neither.
char detect_separator(std::string_view line);

class CsvReader {
 public:
  // Reads `text` from byte `pos`, which starts line number `line`. `file` names errors.
  CsvReader(std::string_view text, std::size_t pos, std::int64_t line, char sep, std::string file);

  // Next record into *fields (trimmed unless quoted; valid until the next call) and the
  // line it starts on into *line. False at the end of the text. Throws ParseError on an
  // unterminated quote, junk after a closing quote or a record over kMaxRecordBytes.
  bool next(std::vector<std::string_view>* fields, std::int64_t* line) {
    bool stable;
    return next(fields, line, &stable);
  }
  // As above; *stable tells whether the fields point into `text` (valid as long as it
  // is) rather than into the reader's scratch buffer (valid until the next call).
  bool next(std::vector<std::string_view>* fields, std::int64_t* line, bool* stable);

 private:
  void read_quoted_record(std::vector<std::string_view>* fields, std::size_t start);
  [[noreturn]] void too_long(std::int64_t line) const;

  std::string_view text_;
  std::size_t pos_;
  std::int64_t line_;
  char sep_;
  std::string file_;
  std::string scratch_;                                     // unescaped quoted records
  std::vector<std::pair<std::size_t, std::size_t>> spans_;  // (offset, length) in scratch_
};

}  // namespace ltd::ingest
