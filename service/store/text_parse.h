#pragma once
// Strict parsing of the numbers and dates given on the command line and in API
// query strings (one place for the CLI and the HTTP API): a plain decimal
// number, finite, with nothing after it (no hex, no "inf"/"nan"); a calendar
// date YYYY-MM-DD that exists (month 1..12, the day within that month, leap
// years counted), years 1970..9999.
#include <cstdint>
#include <optional>
#include <string_view>

namespace ltd::store {

// A finite decimal number ("1.5", "-3", "2e3", an optional leading '+');
// nullopt for anything else, including hex, NaN, infinities and overflow.
std::optional<double> parse_decimal(std::string_view s);

// Milliseconds since 1970-01-01T00:00Z of the date's midnight (the store's
// clock convention: the recorder's local time kept as if UTC); nullopt when
// `s` is not exactly YYYY-MM-DD of an existing date.
std::optional<std::int64_t> parse_iso_date_ms(std::string_view s);

}  // namespace ltd::store
