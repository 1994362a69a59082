-- 0011: beyond the draft gear's capacity, a safety failure (docs/analysis.md §7).
--
-- The reconstruction of a scene reports the connections whose gears went solid
-- and those whose force exceeded the coupler strength limit
-- (engine/gear_capacity.h). A passage with either is a safety failure in the
-- scores, not a large F_cmax: the counts are kept with the scene result, the
-- failure with each score. Rows written before this migration hold NULL
-- (not known; scored as within capacity, as they were).
ALTER TABLE scene_results ADD COLUMN gear_solid_connections INTEGER
  CHECK (gear_solid_connections IS NULL OR gear_solid_connections >= 0);
ALTER TABLE scene_results ADD COLUMN gear_over_limit_connections INTEGER
  CHECK (gear_over_limit_connections IS NULL OR gear_over_limit_connections >= 0);
ALTER TABLE scores ADD COLUMN safety_failed INTEGER NOT NULL DEFAULT 0
  CHECK (safety_failed IN (0, 1));
