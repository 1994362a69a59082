#include "service/store/trips.h"

namespace ltd::store {

std::vector<TripSummary> list_trips(Connection& db) {
  Statement st = db.prepare(
      "SELECT t.id, t.file_id, f.name, f.sha256, t.train_number, t.driver_id, t.driver_name, "
      "t.co_driver_id, t.loco_type, t.loco_number, t.route, t.service_kind, t.loco_role, "
      "t.start_date, t.gross_t, t.length_units, t.payload_t, t.pipe_standard_kpa, t.cars, "
      "t.start_ms, t.end_ms, t.row_count, t.facts, "
      "(SELECT d.duplicate_of FROM duplicate_trips d WHERE d.trip_id = t.id) "
      "FROM trips t JOIN files f ON f.id = t.file_id ORDER BY t.id");
  std::vector<TripSummary> out;
  while (st.step()) {
    TripSummary t;
    t.id = st.int64(0);
    t.file_id = st.int64(1);
    t.file_name = st.text(2);
    t.file_sha256 = st.text(3);
    t.train_number = st.opt_text(4);
    t.driver_id = st.opt_text(5);
    t.driver_name = st.opt_text(6);
    t.co_driver_id = st.opt_text(7);
    t.loco_type = st.opt_text(8);
    t.loco_number = st.opt_text(9);
    t.route = st.opt_text(10);
    t.service_kind = st.opt_text(11);
    t.loco_role = st.opt_text(12);
    t.start_date = st.opt_text(13);
    t.gross_t = st.opt_real(14);
    t.length_units = st.opt_real(15);
    t.payload_t = st.opt_real(16);
    t.pipe_standard_kpa = st.opt_real(17);
    t.cars = st.opt_int64(18);
    t.start_ms = st.int64(19);
    t.end_ms = st.int64(20);
    t.row_count = st.int64(21);
    t.facts_json = st.text(22);
    t.duplicate_of = st.opt_int64(23);
    out.push_back(std::move(t));
  }
  Statement c = db.prepare(
      "SELECT c.trip_id, f.id, f.name, f.sha256, c.rule FROM file_copies c "
      "JOIN files f ON f.id = c.file_id ORDER BY c.trip_id, f.id");
  std::size_t i = 0;  // both in trip id order
  while (c.step()) {
    const std::int64_t trip = c.int64(0);
    while (i < out.size() && out[i].id < trip) ++i;
    if (i == out.size() || out[i].id != trip) continue;
    out[i].copies.push_back({c.int64(1), c.text(2), c.text(3), c.text(4)});
  }
  return out;
}

}  // namespace ltd::store
