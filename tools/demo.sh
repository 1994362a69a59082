#!/usr/bin/env bash
# The demo on embedded default data: set-up, build, then generate the demo
# fleet (21 trips, 3 drivers, 20,000 t on the Daqin-like demo line), import the
# line, ingest the records, score them and serve the dashboard at
# http://127.0.0.1:8080/ (Ctrl-C stops). DEMO_DIR (default demo/) holds the
# files and the store; PORT overrides 8080; DEMO_NO_SERVE=1 stops after scoring.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/bootstrap.sh
bash tools/build.sh
DIR=${DEMO_DIR:-demo}
DB=$DIR/ltdscore.db
BIN=./build/ltdscore
mkdir -p "$DIR"
[ -d "$DIR/fleet" ] || $BIN generate --demo --out "$DIR/fleet"
$BIN line import data/lines/daqin-demo.json --db "$DB"
$BIN ingest "$DIR/fleet" --db "$DB" || true   # re-runs report duplicates
$BIN score --db "$DB" --jobs "$(nproc)"
# The optimiser's recommendation for every scene the trips passed, for each
# train class driven there, so the driver reports' "Recommended" column is
# filled (docs/optimize.md; only a feasible, verified result reaches drivers).
# Skipped when the store has one for the scene and class already.
# DEMO_OPT_GENERATIONS / DEMO_OPT_POPULATION trade quality for time (40 x 30).
sqlite3 -readonly -separator ' ' "$DB" \
  "SELECT DISTINCT s.scene_id, s.train_class FROM current_scene_results s
   WHERE NOT EXISTS (SELECT 1 FROM current_recommendations r
                     WHERE r.scene_id = s.scene_id AND r.train_class = s.train_class)
   ORDER BY 1, 2" |
while read -r scene class; do
  echo "demo: optimising $scene for $class trains" >&2
  $BIN optimize --db "$DB" --scene "$scene" --train-class "$class" --jobs "$(nproc)" \
    --generations "${DEMO_OPT_GENERATIONS:-40}" --population "${DEMO_OPT_POPULATION:-30}" \
    > "$DIR/optimize_${scene//[^A-Za-z0-9._-]/_}_$class.txt" ||
    echo "demo: optimize $scene failed (see $DIR/optimize_*.txt); the report shows no recommendation there" >&2
done
$BIN trips --db "$DB" | head -30
[ "${DEMO_NO_SERVE:-0}" = 1 ] && exit 0
cat > "$DIR/serve.json" <<'JSON'
{"anonymous_role": "analyst"}
JSON
echo "demo: open http://127.0.0.1:${PORT:-8080}/ (anonymous analyst access on loopback only)" >&2
exec $BIN serve --db "$DB" --bind 127.0.0.1 --port "${PORT:-8080}" --config "$DIR/serve.json" --web-root web_static
