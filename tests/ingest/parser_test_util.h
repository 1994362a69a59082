#pragma once
// Helpers shared by the parser tests: parse strings, expect exact errors, compare
// ParsedFile content field by field, GB18030 bytes via iconv.
#include <gtest/gtest.h>
#include <iconv.h>

#include <fstream>
#include <sstream>
#include <string>

#include "ingest/columns.h"
#include "ingest/lkj_parser.h"

namespace ltd::ingest::testing {

inline std::string read_fixture(const std::string& name) {
  std::ifstream in(std::string(LTD_SOURCE_DIR) + "/tests/fixtures/lkj/" + name, std::ios::binary);
  EXPECT_TRUE(in.good()) << name;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string to_gb18030(const std::string& utf8) {
  iconv_t cd = iconv_open("GB18030", "UTF-8");
  EXPECT_NE(cd, reinterpret_cast<iconv_t>(-1));
  std::string out(utf8.size() * 2 + 16, '\0');
  char* src = const_cast<char*>(utf8.data());
  size_t src_left = utf8.size();
  char* dst = out.data();
  size_t dst_left = out.size();
  EXPECT_NE(iconv(cd, &src, &src_left, &dst, &dst_left), static_cast<size_t>(-1));
  iconv_close(cd);
  out.resize(out.size() - dst_left);
  return out;
}

inline ParsedFile parse(const std::string& text, ParseOptions o = {}) {
  if (o.file_name.empty()) o.file_name = "t.csv";
  return parse_lkj(text, o);
}

// Parses `text`, expecting a ParseError at exactly (line, column, field) whose reason
// contains `reason_part`.
inline void expect_error(const std::string& text, std::int64_t line, std::int64_t column,
                         const std::string& field, const std::string& reason_part,
                         ParseOptions o = {}) {
  if (o.file_name.empty()) o.file_name = "t.csv";
  try {
    parse_lkj(text, o);
    ADD_FAILURE() << "no error; expected " << line << ":" << column << " " << reason_part;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file, o.file_name);
    EXPECT_EQ(e.line, line) << e.what();
    EXPECT_EQ(e.column, column) << e.what();
    EXPECT_EQ(e.field, field) << e.what();
    EXPECT_NE(e.reason.find(reason_part), std::string::npos) << e.what();
  }
}

// Expects exactly one warning, at (line, column, field), whose message contains `part`.
inline void expect_one_warning(const ParsedFile& f, std::int64_t line, std::int64_t column,
                               const std::string& field, const std::string& part) {
  ASSERT_EQ(f.warning_count, 1);
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_EQ(f.warnings[0].line, line);
  EXPECT_EQ(f.warnings[0].column, column);
  EXPECT_EQ(f.warnings[0].field, field);
  EXPECT_NE(f.warnings[0].message.find(part), std::string::npos) << f.warnings[0].message;
}

inline void expect_same_header(const analysis::TripHeader& a, const analysis::TripHeader& b) {
  EXPECT_EQ(a.train_number, b.train_number);
  EXPECT_EQ(a.driver_id, b.driver_id);
  EXPECT_EQ(a.driver_name, b.driver_name);
  EXPECT_EQ(a.co_driver_id, b.co_driver_id);
  EXPECT_EQ(a.loco_type, b.loco_type);
  EXPECT_EQ(a.loco_number, b.loco_number);
  EXPECT_EQ(a.route, b.route);
  EXPECT_EQ(a.service_kind, b.service_kind);
  EXPECT_EQ(a.loco_role, b.loco_role);
  EXPECT_EQ(a.device, b.device);
  EXPECT_EQ(a.depot, b.depot);
  EXPECT_EQ(a.start_station, b.start_station);
  EXPECT_EQ(a.end_station, b.end_station);
  EXPECT_EQ(a.start_date, b.start_date);
  EXPECT_EQ(a.gross_t, b.gross_t);
  EXPECT_EQ(a.cars, b.cars);
  EXPECT_EQ(a.length_units, b.length_units);
  EXPECT_EQ(a.payload_t, b.payload_t);
  EXPECT_EQ(a.loaded_cars, b.loaded_cars);
  EXPECT_EQ(a.empty_cars, b.empty_cars);
  EXPECT_EQ(a.passenger_cars, b.passenger_cars);
  EXPECT_EQ(a.pipe_standard_kpa, b.pipe_standard_kpa);
  EXPECT_EQ(a.formation, b.formation);
  // Facts keep the key as written; compare them under their canonical alias.
  ASSERT_EQ(a.facts.size(), b.facts.size());
  for (size_t i = 0; i < a.facts.size(); ++i) {
    EXPECT_EQ(canonical_fact_key(a.facts[i].first), canonical_fact_key(b.facts[i].first)) << i;
    EXPECT_EQ(a.facts[i].second, b.facts[i].second) << i;
  }
}

inline void expect_same_row(const analysis::RecordRow& a, const analysis::RecordRow& b, bool lines = true) {
  if (lines) {
    EXPECT_EQ(a.line, b.line);
  }
  EXPECT_EQ(a.seq, b.seq) << a.line;
  EXPECT_EQ(a.time_ms, b.time_ms) << a.line;
  EXPECT_EQ(a.event_name, b.event_name) << a.line;
  EXPECT_EQ(a.event_code, b.event_code) << a.line;
  EXPECT_EQ(a.route_id, b.route_id) << a.line;
  EXPECT_EQ(a.km_post_m, b.km_post_m) << a.line;
  EXPECT_EQ(a.distance_m, b.distance_m) << a.line;
  EXPECT_EQ(a.signal_id, b.signal_id) << a.line;
  EXPECT_EQ(a.signal_type, b.signal_type) << a.line;
  EXPECT_EQ(a.cab_signal, b.cab_signal) << a.line;
  EXPECT_EQ(a.speed_kmh, b.speed_kmh) << a.line;
  EXPECT_EQ(a.limit_kmh, b.limit_kmh) << a.line;
  EXPECT_EQ(a.handle_state, b.handle_state) << a.line;
  EXPECT_EQ(a.neutral, b.neutral) << a.line;
  EXPECT_EQ(a.direction, b.direction) << a.line;
  EXPECT_EQ(a.mode, b.mode) << a.line;
  EXPECT_EQ(a.handle_level, b.handle_level) << a.line;
  EXPECT_EQ(a.pipe_kpa, b.pipe_kpa) << a.line;
  EXPECT_EQ(a.cylinder_kpa, b.cylinder_kpa) << a.line;
  EXPECT_EQ(a.eq_res_kpa, b.eq_res_kpa) << a.line;
  EXPECT_EQ(a.eq_res2_kpa, b.eq_res2_kpa) << a.line;
  EXPECT_EQ(a.rpm_current, b.rpm_current) << a.line;
  EXPECT_EQ(a.other, b.other) << a.line;
  EXPECT_EQ(a.extra, b.extra) << a.line;
}

inline void expect_same_content(const ParsedFile& a, const ParsedFile& b, bool lines = true) {
  expect_same_header(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) expect_same_row(a.rows[i], b.rows[i], lines);
}

}  // namespace ltd::ingest::testing
