#include "ingest/row_view.h"

namespace ltd::ingest {

void fill_record_row(const RowView& v, analysis::RecordRow& r) {
  auto text = [](std::optional<std::string>& dst, std::string_view s) {
    if (!s.empty()) dst.emplace(s);
  };
  r.line = v.line;
  r.seq = v.seq;
  r.time_ms = v.time_ms;
  r.event_name.assign(v.event_name);
  r.event_code = v.event_code;
  text(r.route_id, v.route_id);
  r.km_post_m = v.km_post;
  r.distance_m = v.distance_m;
  text(r.signal_id, v.signal_id);
  text(r.signal_type, v.signal_type);
  text(r.cab_signal, v.cab_signal);
  r.speed_kmh = v.speed_kmh;
  r.limit_kmh = v.limit_kmh;
  text(r.handle_state, v.handle_state);
  r.neutral = v.neutral;
  r.direction = v.direction;
  r.mode = v.mode;
  r.handle_level = v.handle_level;
  r.pipe_kpa = v.pipe_kpa;
  r.cylinder_kpa = v.cylinder_kpa;
  r.eq_res_kpa = v.eq_res_kpa;
  r.eq_res2_kpa = v.eq_res2_kpa;
  r.rpm_current = v.rpm_current;
  text(r.other, v.other);
  for (const auto& [k, x] : v.extra) r.extra.emplace_back(k, x);
}

}  // namespace ltd::ingest
