-- 0009: line profiles inferred from the records (docs/line-infer.md, docs/store.md).
--
-- line_inferences: one row per inferred profile imported into `lines` (by
-- `ltdscore line infer --import` or `ltdscore score --infer-lines`): the
-- route, the trips its grades rest on and the estimator's summary (per-trip
-- calibration, the fine grid behind the sections). The batch compares its
-- trips / max_trip_id with the route's stored trips to decide when to infer
-- again. Append-only, like the lines it points to.
--
-- trip_analyses.line_id / line_inferred: which stored profile (lines.id) a
-- trip's analysis used, and whether that profile is inferred (1) or surveyed
-- (0); NULL on rows written before 0009 and on trips analysed without a line.
-- Applied by ltd::store::Store inside one transaction. Must not contain BEGIN/COMMIT.

CREATE TABLE line_inferences (
  id           INTEGER PRIMARY KEY,
  line_id      INTEGER NOT NULL REFERENCES lines (id),
  route        TEXT    NOT NULL,
  trips        INTEGER NOT NULL CHECK (trips >= 0),
  drivers      INTEGER NOT NULL CHECK (drivers >= 0),
  max_trip_id  INTEGER NOT NULL CHECK (max_trip_id >= 0),
  trip_ids     TEXT    NOT NULL CHECK (json_valid(trip_ids)),
  method       TEXT    NOT NULL,
  summary      TEXT    NOT NULL CHECK (json_valid(summary)),
  inferred_at  TEXT    NOT NULL
) STRICT;
CREATE INDEX line_inferences_by_route ON line_inferences (route, id);
CREATE INDEX line_inferences_by_line ON line_inferences (line_id);

CREATE TRIGGER line_inferences_no_update BEFORE UPDATE ON line_inferences
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
CREATE TRIGGER line_inferences_no_delete BEFORE DELETE ON line_inferences
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;

ALTER TABLE trip_analyses ADD COLUMN line_id INTEGER REFERENCES lines (id);
ALTER TABLE trip_analyses ADD COLUMN line_inferred INTEGER
  CHECK (line_inferred IS NULL OR line_inferred BETWEEN 0 AND 1);
