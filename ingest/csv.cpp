#include "ingest/csv.h"

#include <algorithm>
#include <cstring>

#include "ingest/lkj_parser.h"

namespace ltd::ingest {
namespace {

inline bool is_ws(char c) { return c == ' ' || c == '\t' || c == '\r'; }

}  // namespace

std::string_view trim_ws(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && is_ws(s[b])) ++b;
  while (e > b && is_ws(s[e - 1])) --e;
  return s.substr(b, e - b);
}

char detect_separator(std::string_view line) {
  std::size_t commas = 0, tabs = 0;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (!quoted) {
      commas += c == ',';
      tabs += c == '\t';
    }
  }
  if (commas == 0 && tabs == 0) return 0;
  return tabs >= commas ? '\t' : ',';
}

CsvReader::CsvReader(std::string_view text, std::size_t pos, std::int64_t line, char sep,
                     std::string file)
    : text_(text), pos_(pos), line_(line), sep_(sep), file_(std::move(file)) {}

void CsvReader::too_long(std::int64_t line) const {
  throw ParseError(file_, line, 0, "",
                   "line too long (over " + std::to_string(kMaxRecordBytes) + " bytes)");
}

bool CsvReader::next(std::vector<std::string_view>* fields, std::int64_t* line, bool* stable) {
  const std::size_t size = text_.size();
  if (pos_ >= size) return false;
  const char* base = text_.data();
  const std::size_t start = pos_;
  const std::size_t rem = size - start;
  // Look for the end of the line no further than the limit (plus "\r\n").
  const std::size_t window = std::min(rem, kMaxRecordBytes + 2);
  const auto* nl = static_cast<const char*>(std::memchr(base + start, '\n', window));
  const bool found_end = nl != nullptr || rem <= kMaxRecordBytes + 1;
  const std::size_t eol = nl ? static_cast<std::size_t>(nl - base) : size;
  const std::size_t scanned = found_end ? eol - start : window;
  if (std::memchr(base + start, '"', scanned) != nullptr) {
    *line = line_;
    *stable = false;
    read_quoted_record(fields, start);
    return true;
  }
  if (!found_end) too_long(line_);
  std::size_t end = eol;
  if (end > start && base[end - 1] == '\r') --end;
  if (end - start > kMaxRecordBytes) too_long(line_);

  *line = line_++;
  *stable = true;
  pos_ = nl ? eol + 1 : size;
  fields->clear();
  const char* p = base + start;
  const char* e = base + end;
  const char sep = sep_;
  for (;;) {
    const char* q = p;
    while (q < e && *q != sep) ++q;
    const char* b = p;
    const char* fe = q;
    while (b < fe && is_ws(*b)) ++b;
    while (fe > b && is_ws(fe[-1])) --fe;
    fields->emplace_back(b, static_cast<std::size_t>(fe - b));
    if (q == e) break;
    p = q + 1;
  }
  return true;
}

// Character-by-character parse of a record that contains a double quote.
void CsvReader::read_quoted_record(std::vector<std::string_view>* fields, std::size_t start) {
  const std::size_t size = text_.size();
  const char* base = text_.data();
  const std::int64_t start_line = line_;
  const char sep = sep_;
  auto blank = [sep](char c) { return c == ' ' || c == '\r' || (c == '\t' && sep != '\t'); };
  scratch_.clear();
  spans_.clear();
  std::size_t i = start;
  for (;;) {
    const auto column = static_cast<std::int64_t>(spans_.size()) + 1;
    while (i < size && blank(base[i]) && !(base[i] == '\r' && i + 1 < size && base[i + 1] == '\n'))
      ++i;
    const std::size_t off = scratch_.size();
    if (i < size && base[i] == '"') {
      const std::int64_t quote_line = line_;
      ++i;
      for (;;) {
        const auto* q = static_cast<const char*>(std::memchr(base + i, '"', size - i));
        if (q == nullptr) {
          throw ParseError(file_, quote_line, column, "",
                           "unterminated quoted field (file truncated?)");
        }
        const auto qi = static_cast<std::size_t>(q - base);
        if (qi - start > kMaxRecordBytes) too_long(start_line);
        for (std::size_t k = i; k < qi; ++k) {
          const char c = base[k];
          if (c == '\n') ++line_;
          if (c == '\r' && k + 1 < qi && base[k + 1] == '\n') continue;  // CRLF -> LF
          scratch_.push_back(c);
        }
        i = qi + 1;
        if (i < size && base[i] == '"') {  // doubled quote
          scratch_.push_back('"');
          ++i;
          continue;
        }
        break;
      }
      while (i < size && blank(base[i])) ++i;
      if (i < size && base[i] != sep && base[i] != '\n') {
        throw ParseError(file_, line_, column, "",
                         "unexpected character after closing quote (quote inside a quoted "
                         "field must be doubled)");
      }
    } else {
      const std::size_t b = i;
      while (i < size && base[i] != sep && base[i] != '\n') ++i;
      if (i - start > kMaxRecordBytes) too_long(start_line);
      const std::string_view v = trim_ws(text_.substr(b, i - b));
      scratch_.append(v);
    }
    spans_.emplace_back(off, scratch_.size() - off);
    if (i - start > kMaxRecordBytes) too_long(start_line);
    if (i < size && base[i] == sep) {
      ++i;
      continue;
    }
    if (i < size) {  // '\n'
      ++i;
      ++line_;
    }
    break;
  }
  pos_ = i;
  fields->clear();
  for (const auto& [o, n] : spans_) fields->emplace_back(scratch_.data() + o, n);
}

}  // namespace ltd::ingest
