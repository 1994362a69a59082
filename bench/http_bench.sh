#!/usr/bin/env bash
# HTTP benchmark (issue #6): wrk against the driver-feedback and trip
# time-series endpoints of `ltdscore serve` on a 10,000-trip store, side by
# side with the same server answering a static file of the same bytes.
#
#   bench/http_bench.sh [BUILD_DIR]          (default: build)
#   env: TRIPS=10000 DRIVERS=50 CONNECTIONS=64 DURATION=10s THREADS=2 SERVER_THREADS=64
#        KEEP=1 keeps the server log; REBUILD=1 rebuilds the 10,000-trip store
#
# The 10,000-trip store is a REPLICA, not 10,000 scored trips (scoring that
# many takes hours on 2 cores): it starts from the really-scored e2e store
# (tests/e2e/make_store.sh: 6 generated trips, ingested and scored by
# `ltdscore score`), and copies in SQL, per new trip, the events (files with a
# new content id, trips shifted in time and given one of $DRIVERS new driver
# ids, every record row) and the current projection rows of its source trip
# (trip_analyses, scene_results, key_points, rule_violations, scene_series)
# under one new complete analysis run with the same parameter hash. The cohort
# scores are then computed for real over all of them (`ltdscore score
# --refresh-only`). Sizes per trip, queries and JSON are those of real trips.
#
# Output: a markdown table (requests/s, p50, p99 from wrk --latency) on stdout,
# with the load average before and after; figures are quoted in
# docs/benchmarks.md. The fixed-path rows are measured after one request has
# computed the answer (the first, uncached answers are timed separately).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="$(cd "${1:-$ROOT/build}" && pwd)"
BIN="$BUILD/ltdscore"
TRIPS="${TRIPS:-10000}"; DRIVERS="${DRIVERS:-50}"
CONNECTIONS="${CONNECTIONS:-64}"; DURATION="${DURATION:-10s}"; THREADS="${THREADS:-2}"
SERVER_THREADS="${SERVER_THREADS:-64}"
command -v wrk >/dev/null || { echo "http_bench: wrk missing (apt-get install wrk; tools/bootstrap.sh)" >&2; exit 2; }
[ -x "$BIN" ] || { echo "http_bench: $BIN missing (cmake --build $BUILD --target ltdscore)" >&2; exit 2; }

OUT="$BUILD/bench-http"
mkdir -p "$OUT"
SMALL="$BUILD/e2e/store.db"
[ -f "$SMALL" ] || bash "$ROOT/tests/e2e/make_store.sh" "$BIN" "$ROOT" "$BUILD/e2e" >&2
BIG="$OUT/store-$TRIPS.db"

cols() { sqlite3 "$1" "SELECT group_concat(name, ', ') FROM pragma_table_info('$2')"; }
# select_list DB TABLE ALIAS 'col=expr' ...: the table's columns as ALIAS.col,
# with the given columns replaced by expressions.
select_list() {
  local db="$1" table="$2" alias="$3"; shift 3
  local out="" c e kv
  while read -r c; do
    e="$alias.\"$c\""
    for kv in "$@"; do [ "${kv%%=*}" = "$c" ] && e="${kv#*=}"; done
    out="${out:+$out, }$e"
  done < <(sqlite3 "$db" "SELECT name FROM pragma_table_info('$table')")
  echo "$out"
}

if [ "${REBUILD:-0}" = 1 ] || [ ! -f "$BIG" ]; then
  t0=$(date +%s)
  FINAL="$BIG"; BIG="$OUT/building.db"   # renamed when whole
  rm -f "$FINAL" "$BIG" "$BIG-wal" "$BIG-shm"
  sqlite3 "$SMALL" "VACUUM INTO '$BIG'"
  "$BIN" trips --db "$BIG" >/dev/null   # migrations, WAL
  NSRC=$(sqlite3 "$BIG" "SELECT COUNT(*) FROM current_trip_analyses WHERE status = 'ok'")
  EXTRA=$(( TRIPS - $(sqlite3 "$BIG" "SELECT COUNT(*) FROM trips") ))
  echo "http_bench: replicating $NSRC scored trips into $TRIPS trips ($DRIVERS drivers) in $BIG" >&2
  REC=$(select_list "$BIG" records r "trip_id=rep.new_id" "time_ms=r.time_ms + rep.shift_ms")
  TRIPC=$(select_list "$BIG" trips t "id=rep.new_id" "file_id=rep.new_id" "driver_id=rep.driver_id" \
    "driver_name=rep.driver_name" "start_ms=t.start_ms + rep.shift_ms" "end_ms=t.end_ms + rep.shift_ms" \
    "start_date=date((t.start_ms + rep.shift_ms) / 1000, 'unixepoch')")
  FILEC=$(select_list "$BIG" files f "id=rep.new_id" "sha256=printf('%016x', rep.new_id) || substr(f.sha256, 17)" \
    "name=f.name || '.r' || rep.new_id")
  TAC=$(select_list "$BIG" trip_analyses x "run_id=(SELECT id FROM newrun)" "trip_id=rep.new_id" "driver_id=rep.driver_id")
  SRC=$(select_list "$BIG" scene_results x "run_id=(SELECT id FROM newrun)" "trip_id=rep.new_id" "driver_id=rep.driver_id")
  KPC=$(select_list "$BIG" key_points x "run_id=(SELECT id FROM newrun)" "trip_id=rep.new_id")
  RVC=$(select_list "$BIG" rule_violations x "run_id=(SELECT id FROM newrun)" "trip_id=rep.new_id")
  SSC=$(select_list "$BIG" scene_series x "run_id=(SELECT id FROM newrun)" "trip_id=rep.new_id")
  RUNC=$(select_list "$BIG" analysis_runs a "id=(SELECT MAX(id) + 1 FROM analysis_runs)" \
    "started_at=strftime('%Y-%m-%dT%H:%M:%fZ', 'now')" "finished_at=strftime('%Y-%m-%dT%H:%M:%fZ', 'now')" \
    "trips_total=$EXTRA" "trips_ok=$EXTRA" "trips_failed=0" "resumed=0" \
    "note='bench/http_bench.sh: replica of run ' || a.id")
  sqlite3 -bail "$BIG" <<SQL
PRAGMA foreign_keys = OFF;
BEGIN;
CREATE TEMP TABLE src AS
  SELECT ROW_NUMBER() OVER (ORDER BY trip_id) - 1 AS idx, trip_id AS id
  FROM current_trip_analyses WHERE status = 'ok';
CREATE TEMP TABLE rep AS
  WITH RECURSIVE n(j) AS (SELECT 0 UNION ALL SELECT j + 1 FROM n WHERE j + 1 < $EXTRA)
  SELECT n.j, (SELECT MAX(id) FROM main.trips) + 1 + n.j AS new_id, src.id AS src_id,
         printf('%d', 6000 + (n.j % $DRIVERS)) AS driver_id, '司机' || (n.j % $DRIVERS) AS driver_name,
         (n.j / $NSRC + 1) * 21600000 AS shift_ms
  FROM n JOIN src ON src.idx = n.j % $NSRC;
CREATE TEMP TABLE newrun AS SELECT MAX(id) + 1 AS id FROM analysis_runs;
INSERT INTO analysis_runs SELECT $RUNC FROM analysis_runs a
  WHERE a.id = (SELECT MAX(id) FROM analysis_runs WHERE status = 'complete');
INSERT INTO files SELECT $FILEC FROM rep JOIN trips t ON t.id = rep.src_id JOIN files f ON f.id = t.file_id ORDER BY rep.new_id;
INSERT INTO trips SELECT $TRIPC FROM rep JOIN trips t ON t.id = rep.src_id ORDER BY rep.new_id;
INSERT INTO records SELECT $REC FROM rep JOIN records r ON r.trip_id = rep.src_id ORDER BY rep.new_id, r.seq;
INSERT INTO trip_analyses SELECT $TAC FROM rep JOIN current_trip_analyses x ON x.trip_id = rep.src_id;
INSERT INTO scene_results SELECT $SRC FROM rep JOIN current_scene_results x ON x.trip_id = rep.src_id;
INSERT INTO key_points SELECT $KPC FROM rep JOIN current_key_points x ON x.trip_id = rep.src_id;
INSERT INTO rule_violations SELECT $RVC FROM rep JOIN current_rule_violations x ON x.trip_id = rep.src_id;
INSERT INTO scene_series SELECT $SSC FROM rep JOIN current_scene_series x ON x.trip_id = rep.src_id;
COMMIT;
PRAGMA foreign_keys = ON;
PRAGMA foreign_key_check;
SQL
  "$BIN" score --db "$BIG" --refresh-only --quiet
  sqlite3 "$BIG" "PRAGMA wal_checkpoint(TRUNCATE); ANALYZE;" >/dev/null
  echo "http_bench: $(sqlite3 "$BIG" "SELECT COUNT(*) FROM trips") trips, $(sqlite3 "$BIG" "SELECT COUNT(*) FROM records") records," \
       "$(sqlite3 "$BIG" "SELECT COUNT(DISTINCT driver_id) FROM trips") drivers, $(sqlite3 "$BIG" "SELECT COUNT(*) FROM current_scores") scores," \
       "$(( $(stat -c %s "$BIG") / 1048576 )) MiB, built in $(( $(date +%s) - t0 )) s" >&2
  rm -f "$BIG-wal" "$BIG-shm" "$BIG.score.lock"
  mv "$BIG" "$FINAL"; BIG="$FINAL"
fi

# Server: analyst on loopback without a token (as the demo), no access log.
WORK="$(mktemp -d "${TMPDIR:-/tmp}/ltd-http-bench.XXXXXX")"
mkdir -p "$WORK/web"
# One address makes every connection: the per-client cap must admit them all.
printf '{"anonymous_role": "analyst", "max_connections_per_client": %d}\n' "$CONNECTIONS" > "$WORK/serve.json"
PORT=$((20080 + RANDOM % 1000))
PID=""
cleanup() { [ -n "$PID" ] && kill "$PID" 2>/dev/null; wait 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT INT TERM
"$BIN" serve --db "$BIG" --port "$PORT" --config "$WORK/serve.json" --web-root "$WORK/web" \
  --threads "$SERVER_THREADS" --quiet >"$OUT/server.log" 2>&1 &
PID=$!
for _ in $(seq 1 100); do curl -fsS "http://127.0.0.1:$PORT/api/v1/health" >/dev/null 2>&1 && break; sleep 0.1; done
BASE="http://127.0.0.1:$PORT"
DRIVER=$(sqlite3 "$BIG" "SELECT driver_id FROM trips WHERE driver_id LIKE '6%' GROUP BY driver_id ORDER BY driver_id LIMIT 1")
TRIP=$(sqlite3 "$BIG" "SELECT MAX(id) FROM trips")
FEEDBACK="/api/v1/drivers/$DRIVER/feedback"
SERIES="/api/v1/trips/$TRIP/series?points=1000"
# The static twins: the same bytes as the API answers, as files of the web root.
t1=$(date +%s%N); curl -fsS "$BASE$FEEDBACK" -o "$WORK/web/feedback.json"; t2=$(date +%s%N)
curl -fsS "$BASE$SERIES" -o "$WORK/web/series.json"; t3=$(date +%s%N)
echo "http_bench: first (uncached) answers: feedback $(( (t2 - t1) / 1000000 )) ms ($(stat -c %s "$WORK/web/feedback.json") B)," \
     "series $(( (t3 - t2) / 1000000 )) ms ($(stat -c %s "$WORK/web/series.json") B)" >&2

# Rotating over every driver / trip (each answer computed once per generation,
# then cached): wrk Lua picking a random path per request.
cat > "$WORK/rotate.lua" <<LUA
local paths = {}
function init(args)
  for line in io.lines(args[1]) do paths[#paths + 1] = line end
  math.randomseed(os.time() + tonumber(tostring({}):sub(8), 16) % 1000)
end
function request() return wrk.format("GET", paths[math.random(#paths)]) end
LUA
sqlite3 "$BIG" "SELECT DISTINCT '/api/v1/drivers/' || driver_id || '/feedback' FROM trips" > "$WORK/drivers.txt"
sqlite3 "$BIG" "SELECT '/api/v1/trips/' || id || '/series?points=1000' FROM trips" > "$WORK/trips.txt"

run() {  # label path [lua list]
  local label="$1" path="$2" out
  if [ -n "${3:-}" ]; then
    out=$(wrk -t"$THREADS" -c"$CONNECTIONS" -d"$DURATION" --latency -s "$WORK/rotate.lua" "$BASE/" -- "$3")
  else
    out=$(wrk -t"$THREADS" -c"$CONNECTIONS" -d"$DURATION" --latency "$BASE$path")
  fi
  echo "$out" > "$OUT/wrk-$(echo "$label" | tr ' /' '__').txt"
  local rps p50 p99 errs
  rps=$(awk '/Requests\/sec/ {print $2}' <<<"$out")
  p50=$(awk '$1 == "50%" {print $2}' <<<"$out")
  p99=$(awk '$1 == "99%" {print $2}' <<<"$out")
  errs=$(awk '/Non-2xx|Socket errors/ {print}' <<<"$out" | tr '\n' ' ')
  printf '| %s | %s | %s | %s | %s |\n' "$label" "$rps" "$p50" "$p99" "${errs:-none}"
}
echo "wrk -t$THREADS -c$CONNECTIONS -d$DURATION --latency; server --threads $SERVER_THREADS; $TRIPS trips, $DRIVERS replica drivers"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) CPUs; the server's busy threads count too)"
echo
echo "| target | requests/s | p50 | p99 | errors |"
echo "|---|---|---|---|---|"
run "feedback $FEEDBACK" "$FEEDBACK"
run "static feedback.json (same bytes)" "/feedback.json"
run "series $SERIES" "$SERIES"
run "static series.json (same bytes)" "/series.json"
run "feedback, random driver of $(wc -l < "$WORK/drivers.txt")" "" "$WORK/drivers.txt"
run "series, random trip of $(wc -l < "$WORK/trips.txt")" "" "$WORK/trips.txt"
echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
