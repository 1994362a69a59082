-- 0006: binary LKJ records (docs/lkj-binary.md) and trips found by content.
--
-- A binary record is no text: files.encoding is 'lkj-binary' and files.separator
-- '' for it. Only the CHECK texts of files change (the documented procedure for
-- CHECK changes, as in 0005); every value accepted before is accepted still.
PRAGMA writable_schema = ON;
UPDATE sqlite_schema
SET sql = replace(replace(sql,
      'CHECK (encoding IN (''utf-8'', ''utf-8-bom'', ''gb18030''))',
      'CHECK (encoding IN (''utf-8'', ''utf-8-bom'', ''gb18030'', ''lkj-binary''))'),
      'CHECK (separator IN ('','', char(9)))',
      'CHECK (separator IN ('','', char(9), ''''))')
WHERE type = 'table' AND name = 'files';
PRAGMA writable_schema = RESET;

-- The same trip from another file (a binary record and its text export, or two
-- exports of one record) is found by its start time first (docs/store.md,
-- "Trip identity"): one index probe per ingested file.
CREATE INDEX trips_by_start ON trips (start_ms);
