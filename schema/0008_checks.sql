-- 0008: the depot check list (docs/checks.md) as projections of the trip
-- analysis, rebuilt like every analysis result (`ltdscore score --rebuild`).
-- One row per item of the catalogue and analysed trip (its status), one row
-- per hit of a fired item. Applied inside one transaction; no BEGIN/COMMIT.

CREATE TABLE check_results (
  run_id     INTEGER NOT NULL,
  trip_id    INTEGER NOT NULL,
  check_id   TEXT    NOT NULL,  -- stable item id (engine/analysis/checks.cpp)
  group_id   TEXT    NOT NULL,
  judged     INTEGER NOT NULL CHECK (judged IN (0, 1)),  -- 0: listed, not a rule break
  status     TEXT    NOT NULL CHECK (status IN ('fired', 'passed', 'skipped')),
  reason     TEXT,
  hits       INTEGER NOT NULL CHECK (hits >= 0 AND ((status = 'fired') = (hits > 0))),
  PRIMARY KEY (run_id, trip_id, check_id),
  FOREIGN KEY (run_id, trip_id) REFERENCES trip_analyses (run_id, trip_id)
) STRICT, WITHOUT ROWID;
CREATE INDEX check_results_by_check ON check_results (check_id, status);

CREATE TABLE check_hits (
  run_id      INTEGER NOT NULL,
  trip_id     INTEGER NOT NULL,
  check_id    TEXT    NOT NULL,
  seq         INTEGER NOT NULL CHECK (seq >= 1),  -- time order within the item
  row_index   INTEGER,  -- 0-based record row
  t_s         REAL,
  km_post_m   REAL,
  value       REAL,
  "limit"     REAL,
  unit        TEXT,
  "values"    TEXT    NOT NULL CHECK (json_valid("values")),
  message_zh  TEXT    NOT NULL,
  message_en  TEXT    NOT NULL,
  scene_id    TEXT,
  PRIMARY KEY (run_id, trip_id, check_id, seq),
  FOREIGN KEY (run_id, trip_id, check_id) REFERENCES check_results (run_id, trip_id, check_id)
) STRICT, WITHOUT ROWID;

CREATE TRIGGER check_results_no_update BEFORE UPDATE ON check_results
BEGIN SELECT RAISE(ABORT, 'projections are append-only'); END;
CREATE TRIGGER check_results_no_delete BEFORE DELETE ON check_results
BEGIN SELECT RAISE(ABORT, 'projections are append-only'); END;
CREATE TRIGGER check_hits_no_update BEFORE UPDATE ON check_hits
BEGIN SELECT RAISE(ABORT, 'projections are append-only'); END;
CREATE TRIGGER check_hits_no_delete BEFORE DELETE ON check_hits
BEGIN SELECT RAISE(ABORT, 'projections are append-only'); END;

-- The current analysis of each trip (current_runs_by_trip), with the trip's
-- driver (trips.driver_id) and start (trips.start_ms) for the period queries.
CREATE VIEW current_check_results AS
SELECT r.*, t.driver_id AS driver_id, t.start_ms AS start_ms
FROM check_results r
JOIN current_runs_by_trip c ON c.trip_id = r.trip_id AND c.run_id = r.run_id
JOIN trips t ON t.id = r.trip_id;

CREATE VIEW current_check_hits AS
SELECT h.*, t.driver_id AS driver_id, t.start_ms AS start_ms
FROM check_hits h
JOIN current_runs_by_trip c ON c.trip_id = h.trip_id AND c.run_id = h.run_id
JOIN trips t ON t.id = h.trip_id;
