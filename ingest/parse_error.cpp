#include <cstdio>

#include "ingest/lkj_parser.h"

namespace ltd::ingest {

ParseError::ParseError(std::string file_, std::int64_t line_, std::int64_t column_,
                       std::string field_, std::string reason_)
    : std::runtime_error(file_ + ":" + std::to_string(line_) + ":" + std::to_string(column_) +
                         ": " + (field_.empty() ? "" : field_ + ": ") + reason_),
      file(std::move(file_)),
      field(std::move(field_)),
      reason(std::move(reason_)),
      line(line_),
      column(column_) {}

namespace {
std::string at_byte_prefix(const std::string& file, std::int64_t offset) {
  char hex[24];
  std::snprintf(hex, sizeof hex, "0x%llX", static_cast<unsigned long long>(offset));
  return file + ": byte " + std::to_string(offset) + " (" + hex + "): ";
}
}  // namespace

ParseError::ParseError(std::string file_, AtByte at, std::string field_, std::string reason_)
    : std::runtime_error(at_byte_prefix(file_, at.offset) + (field_.empty() ? "" : field_ + ": ") +
                         reason_),
      file(std::move(file_)),
      field(std::move(field_)),
      reason(std::move(reason_)),
      byte_offset(at.offset) {}

}  // namespace ltd::ingest
