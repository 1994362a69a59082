#!/usr/bin/env bash
# Browser test of the dashboard against a real `ltdscore serve`.
#   tests/browser/run.sh [LTDSCORE_BIN] [DB] [OUT_DIR]
# or env LTDSCORE_BIN, LTD_DB, LTD_OUT_DIR. LTD_FIXTURES=1 opens the pages with
# ?fixtures=1 (dashboard data from web_static/dev/fixtures; the server then only
# serves the static files and /api/v1/health). Starts the server on a free
# loopback port with anonymous_role analyst, waits for /api/v1/health, runs
# tests/browser/dashboard_test.mjs, stops the server.
# Exit: 0 pass, 1 test failed, 2 setup error, 77 skipped (no chromium / node /
# playwright-core: ctest SKIP_RETURN_CODE 77).
# LTD_DB_COPY=1 serves a snapshot of DB (sqlite3 VACUUM INTO a temp dir), so a
# store shared with other tests (the ctest e2e fixture) is never written.
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
BIN="${1:-${LTDSCORE_BIN:-}}"
DB="${2:-${LTD_DB:-}}"
OUT="${3:-${LTD_OUT_DIR:-$PWD/browser-out}}"
CHROMIUM="${LTD_CHROMIUM:-/usr/bin/chromium}"

die() { echo "browser/run.sh: $*" >&2; exit 2; }
skip() { echo "browser/run.sh: SKIP: $*" >&2; exit 77; }
[ -n "$BIN" ] && [ -x "$BIN" ] || die "usage: run.sh LTDSCORE_BIN DB [OUT_DIR] (ltdscore binary '$BIN' not executable)"
[ -n "$DB" ] && [ -e "$DB" ] || die "store '$DB' not found (create one with: ltdscore ingest tests/fixtures/lkj --db DB)"
command -v node >/dev/null || skip "node not installed"
[ -x "$CHROMIUM" ] || skip "$CHROMIUM missing (apt-get install chromium; tools/bootstrap.sh)"
[ -d "$ROOT/web_static/node_modules/playwright-core" ] || skip "web_static/node_modules/playwright-core missing (cd web_static && npm ci)"
[ -f "$ROOT/web_static/node_modules/echarts/dist/echarts.min.js" ] || skip "ECharts missing (cd web_static && npm ci)"
mkdir -p "$OUT"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/ltd-browser.XXXXXX")"
if [ "${LTD_DB_COPY:-0}" = 1 ]; then
  sqlite3 "$DB" "VACUUM INTO '$WORK/store.db'" || die "cannot snapshot $DB"
  DB="$WORK/store.db"
fi
CFG="$WORK/serve.json"
printf '{"anonymous_role": "analyst"}\n' > "$CFG"
LOG="$OUT/server.log"
PID=""
cleanup() {
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
    kill "$PID" 2>/dev/null
    for _ in $(seq 1 50); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$PID" 2>/dev/null
  fi
  rm -rf "$WORK"
}
trap cleanup EXIT INT TERM

health() { curl -fsS --max-time 2 "http://127.0.0.1:$1/api/v1/health" >/dev/null 2>&1; }
PORT=""
for attempt in 1 2 3 4 5; do
  CAND=$((18080 + RANDOM % 1000))
  health "$CAND" && continue   # somebody else is serving there
  "$BIN" serve --db "$DB" --bind 127.0.0.1 --port "$CAND" --config "$CFG" --web-root "$ROOT/web_static" >"$LOG" 2>&1 &
  PID=$!
  for _ in $(seq 1 150); do            # up to 30 s (busy machine)
    kill -0 "$PID" 2>/dev/null || break
    if health "$CAND"; then PORT="$CAND"; break; fi
    sleep 0.2
  done
  [ -n "$PORT" ] && break
  kill "$PID" 2>/dev/null; wait "$PID" 2>/dev/null; PID=""
  echo "browser/run.sh: server did not come up on port $CAND (attempt $attempt):" >&2
  tail -5 "$LOG" >&2
done
[ -n "$PORT" ] || die "could not start '$BIN serve' (log: $LOG)"
echo "browser/run.sh: ltdscore serve on http://127.0.0.1:$PORT/ (pid $PID, log $LOG)"

LTD_BASE_URL="http://127.0.0.1:$PORT/" LTD_CHROMIUM="$CHROMIUM" \
  node "$HERE/dashboard_test.mjs" "$OUT"
RC=$?
exit $RC
