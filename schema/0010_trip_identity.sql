-- 0010: trip identity by content (docs/store.md "Trip identity").
--
-- A trip is known by the SHA-256 of the canonical form of its header facts and
-- records as stored (service/store/trip_identity.h), whatever the bytes of the
-- file it came from. A file whose content is a stored trip is still a file event
-- (a files row), but it holds no second trip: file_copies says which trip it is.

-- One row per trip: its content hash. Written with the trip, in its transaction.
CREATE TABLE trip_contents (
  trip_id INTEGER PRIMARY KEY REFERENCES trips (id),
  sha256  TEXT    NOT NULL
                  CHECK (length(sha256) = 64 AND sha256 NOT GLOB '*[^0-9a-f]*')
) STRICT;
CREATE INDEX trip_contents_by_sha256 ON trip_contents (sha256);

-- A file that is another copy of a stored trip: `rule` = 'content' (the same
-- canonical content) or 'same-trip' (a binary record and a text export of one
-- journey, the start/end/facts rule). `name_hex`: the original bytes of a file
-- name that was not UTF-8 (files.name holds U+FFFD), else NULL.
CREATE TABLE file_copies (
  file_id  INTEGER PRIMARY KEY REFERENCES files (id),
  trip_id  INTEGER NOT NULL REFERENCES trips (id),
  rule     TEXT    NOT NULL CHECK (rule = 'content' OR rule = 'same-trip'),
  name_hex TEXT
) STRICT;
CREATE INDEX file_copies_by_trip ON file_copies (trip_id);

CREATE TRIGGER trip_contents_no_update BEFORE UPDATE ON trip_contents
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
CREATE TRIGGER trip_contents_no_delete BEFORE DELETE ON trip_contents
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
CREATE TRIGGER file_copies_no_update BEFORE UPDATE ON file_copies
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
CREATE TRIGGER file_copies_no_delete BEFORE DELETE ON file_copies
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;

-- Trips stored before this migration (when identity was the file's bytes) get
-- their hash now; ltd_trip_content_sha256 is registered by the store on open.
INSERT INTO trip_contents (trip_id, sha256)
SELECT id, ltd_trip_content_sha256(id) FROM trips ORDER BY id;

-- Trips that repeat the content of an earlier trip (only possible for trips
-- stored before 0010): kept as events, but not analysed, scored or in a cohort.
CREATE VIEW duplicate_trips AS
SELECT c.trip_id, f.trip_id AS duplicate_of
FROM trip_contents c
JOIN (SELECT sha256, min(trip_id) AS trip_id FROM trip_contents GROUP BY sha256) f
  ON f.sha256 = c.sha256
WHERE c.trip_id <> f.trip_id;
