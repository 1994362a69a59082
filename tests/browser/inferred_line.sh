#!/usr/bin/env bash
# Browser test of a trip whose forces rest on an inferred line profile.
#   tests/browser/inferred_line.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]
# Generates 4 trips of HXD1 + 50 C80 on the test line infer-c
# (tests/fixtures/lines/infer-c.json), ingests them into a fresh store WITHOUT
# importing that line, and scores them with `score --infer-lines` (route 73 gets
# an inferred profile, docs/line-infer.md), then runs run.sh on that store with
# LTD_ONLY_TRIP=1 LTD_EXPECT_INFERRED=1: the facts say the forces rest on the
# inferred profile, and the trip page draws its grade with the 95 % band.
# Exit as run.sh.
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
BIN="${1:?usage: inferred_line.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]}"
SRC="${2:?usage: inferred_line.sh LTDSCORE_BIN SOURCE_DIR [OUT_DIR]}"
OUT="${3:-$PWD/browser-inferred-out}"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/ltd-inferred-line.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
DB="$WORK/store.db"
"$BIN" generate --line "$SRC/tests/fixtures/lines/infer-c.json" --formation 'HXD1 + C80×50' \
  --drivers 2 --trips 4 --threads 2 --quiet --out "$WORK/fleet" \
  || { echo "inferred_line.sh: generate failed" >&2; exit 2; }
rm -f "$WORK"/fleet/*.truth.json
"$BIN" ingest "$WORK/fleet" --db "$DB" >/dev/null || { echo "inferred_line.sh: ingest failed" >&2; exit 2; }
"$BIN" score --db "$DB" --infer-lines --quiet || { echo "inferred_line.sh: score failed" >&2; exit 2; }
TRIP="$(sqlite3 "$DB" 'SELECT MIN(id) FROM trips')"
LTD_ONLY_TRIP=1 LTD_EXPECT_INFERRED=1 LTD_TRIP_ID="$TRIP" bash "$HERE/run.sh" "$BIN" "$DB" "$OUT"
