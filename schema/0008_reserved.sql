-- 0008: reserved for the depot check list (another branch). This placeholder
-- only keeps the migrations gap-free (1..n) on the line-inference branch so
-- that 0009 applies; it is replaced by that branch's 0008 when both are merged.
SELECT 1;
