#!/usr/bin/env bash
# The shared, really-scored store of the end-to-end tests (ctest fixture
# `e2e_store`, FIXTURES_SETUP; docs in tests/e2e/README.md).
#   tests/e2e/make_store.sh LTDSCORE_BIN SOURCE_DIR OUT_DIR
# Builds, with the binary's own commands:
#   OUT_DIR/store.db   8 generated trips of 3 drivers on daqin-demo; the first 6
#                      ingested and scored (`ltdscore score --jobs 2`), WAL
#                      checkpointed into the main file (copy the .db alone)
#   OUT_DIR/fleet/     the 6 ingested LKJ files (+ .truth.json)
#   OUT_DIR/spare/     2 more LKJ files of the same drivers, NOT ingested
#                      (for tests that ingest while serving)
# Reused as is when OUT_DIR/stamp matches the sha256 of the binary and of this
# script (same binary => same bytes: generation is seeded); LTD_E2E_REBUILD=1
# forces a rebuild. Built in OUT_DIR.tmp and renamed, so a killed run never
# leaves a half store behind.
set -euo pipefail
BIN="$1"; SRC="$2"; OUT="$3"
stamp="$(sha256sum "$BIN" "$0" | awk '{print $1}' | tr '\n' ' ')"
if [ "${LTD_E2E_REBUILD:-0}" != 1 ] && [ -f "$OUT/stamp" ] && [ "$(cat "$OUT/stamp")" = "$stamp" ] \
   && [ -f "$OUT/store.db" ]; then
  echo "e2e store: reusing $OUT/store.db (same binary)"
  exit 0
fi
TMP="$OUT.tmp"
rm -rf "$TMP"
mkdir -p "$TMP/fleet" "$TMP/spare"
t0=$(date +%s)
"$BIN" generate --line daqin-demo --drivers 3 --trips 8 --seed 7 --dt 0.05 --threads 2 --quiet \
  --out "$TMP/generated"
# Trips in generation order (the drivers take turns): the first 6 are the
# fleet (2 per driver), the last 2 the spare files.
mapfile -t files < <(cd "$TMP/generated" && ls | grep -v '\.truth\.json$' | sort -t. -k2)
[ "${#files[@]}" -eq 8 ] || { echo "e2e store: expected 8 generated files, got ${#files[@]}" >&2; exit 1; }
for i in "${!files[@]}"; do
  f="${files[$i]}"; base="${f%.*}"
  dest="$TMP/fleet"; [ "$i" -ge 6 ] && dest="$TMP/spare"
  mv "$TMP/generated/$f" "$dest/"
  [ -f "$TMP/generated/$base.truth.json" ] && mv "$TMP/generated/$base.truth.json" "$dest/"
done
rm -rf "$TMP/generated"
DB="$TMP/store.db"
"$BIN" line import "$SRC/data/lines/daqin-demo.json" --db "$DB" >/dev/null
"$BIN" ingest "$TMP/fleet" --db "$DB" >/dev/null
"$BIN" score --db "$DB" --jobs 2 --quiet
# Everything in the main file: a copy of store.db alone is the whole store.
[ "$(sqlite3 "$DB" 'PRAGMA wal_checkpoint(TRUNCATE);' | cut -d'|' -f1)" = 0 ] \
  || { echo "e2e store: checkpoint failed" >&2; exit 1; }
[ "$(sqlite3 "$DB" 'PRAGMA integrity_check;')" = ok ] || { echo "e2e store: integrity_check failed" >&2; exit 1; }
rm -f "$DB.score.lock" "$DB-wal" "$DB-shm"
echo "$stamp" > "$TMP/stamp"
rm -rf "$OUT"
mv "$TMP" "$OUT"
echo "e2e store: $OUT/store.db ($(sqlite3 "$OUT/store.db" 'SELECT COUNT(*) FROM trips') trips," \
     "$(sqlite3 "$OUT/store.db" 'SELECT COUNT(*) FROM current_scores') scores) in $(( $(date +%s) - t0 )) s"
