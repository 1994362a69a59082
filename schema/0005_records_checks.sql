-- 0005: the same CHECK constraints on records, written without IN lists.
--
-- SQLite codes an IN list of three or more values inside a CHECK constraint by
-- building an ephemeral b-tree for every row checked (the list is not hoisted
-- out of the row loop as it is in a query), which tripled the cost of an
-- INSERT into records (docs/store.md, "Ingest performance choices"). The
-- rewritten constraints accept and refuse exactly the same values (the columns
-- are STRICT INTEGER / TEXT; NULL passes both forms):
--   direction IN (-1, 0, 1)               -> direction BETWEEN -1 AND 1
--   mode IN ('idle', 'traction', 'brake') -> mode = 'idle' OR mode = 'traction' OR mode = 'brake'
-- Only the table's SQL text changes (the documented procedure for CHECK
-- changes, which do not touch stored content); RESET makes this connection
-- re-read the schema. Other connections already open keep the old, equivalent
-- text until they next load the schema.
PRAGMA writable_schema = ON;
UPDATE sqlite_schema
SET sql = replace(replace(sql,
      'CHECK (direction IN (-1, 0, 1))', 'CHECK (direction BETWEEN -1 AND 1)'),
      'CHECK (mode IN (''idle'', ''traction'', ''brake''))',
      'CHECK (mode = ''idle'' OR mode = ''traction'' OR mode = ''brake'')')
WHERE type = 'table' AND name = 'records';
PRAGMA writable_schema = RESET;
