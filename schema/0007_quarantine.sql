-- 0007: quarantined trips (docs/analysis.md, "Quarantine"; docs/store.md).
--
-- A trip whose record fails the data-quality gate gets a trip_analyses row of
-- status 'quarantined': its error lists the reasons, its analysis JSON is
-- {"quarantined": true, "quality_gate": {...}}, and it has no scene results,
-- so it is in no cohort. The events are untouched; the row belongs to a run
-- and its parameter hash (which includes the gate's version), so a changed
-- gate releases the trip on the next run. Only CHECK texts change (the
-- documented procedure, as in 0005): every row accepted before is accepted
-- still.
PRAGMA writable_schema = ON;
UPDATE sqlite_schema
SET sql = replace(replace(sql,
      'CHECK (status IN (''ok'', ''failed''))',
      'CHECK (status = ''ok'' OR status = ''failed'' OR status = ''quarantined'')'),
      'CHECK ((status = ''failed'') = (error IS NOT NULL))',
      'CHECK ((status <> ''ok'') = (error IS NOT NULL))')
WHERE type = 'table' AND name = 'trip_analyses';
PRAGMA writable_schema = RESET;

-- The quarantined trips of the current analysis, with their reasons.
CREATE VIEW current_quarantined_trips AS
SELECT trip_id, run_id, driver_id, error AS reasons,
       json_extract(analysis, '$.quality_gate') AS quality_gate
FROM current_trip_analyses WHERE status = 'quarantined';
