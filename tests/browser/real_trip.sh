#!/usr/bin/env bash
# Browser test of the trip page of the shared real LKJ export (no line profile).
#   tests/browser/real_trip.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]
# Ingests SOURCE_DIR/../shared/data/real-lkj/1906_23501_2118982_001.csv into a
# fresh store and scores it with the binary's own commands (no line profile is
# imported: route 5 has none), then runs run.sh on that store with
# LTD_ONLY_TRIP=1 LTD_EXPECT_NO_LINE=1: the trip page renders the timeline
# charts, and "no line profile" stands where the forces would be.
# Exit as run.sh; 77 (skipped) also when the real export is absent.
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
BIN="${1:?usage: real_trip.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]}"
SRC="${2:?usage: real_trip.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]}"
OUT="${3:-$PWD/browser-real-out}"
CSV="$SRC/../shared/data/real-lkj/1906_23501_2118982_001.csv"
[ -f "$CSV" ] || { echo "real_trip.sh: SKIP: $CSV absent (the shared real export is not beside this checkout)" >&2; exit 77; }
WORK="$(mktemp -d "${TMPDIR:-/tmp}/ltd-real-trip.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
DB="$WORK/store.db"
"$BIN" ingest "$CSV" --db "$DB" >/dev/null || { echo "real_trip.sh: ingest failed" >&2; exit 2; }
"$BIN" score --db "$DB" --quiet || { echo "real_trip.sh: score failed" >&2; exit 2; }
TRIP="$(sqlite3 "$DB" 'SELECT MIN(id) FROM trips')"
LTD_ONLY_TRIP=1 LTD_EXPECT_NO_LINE=1 LTD_TRIP_ID="$TRIP" bash "$HERE/run.sh" "$BIN" "$DB" "$OUT"
