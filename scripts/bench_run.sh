#!/usr/bin/env bash
# The episode runner's benchmark: the expert on an env's default suite with --jobs 1 and --jobs 2
# (wall time, episodes per minute, peak RSS per worker) and the harness overhead per tool call
# (median and 90th percentile of the steps' latency: the tool, the judge and the image encoding,
# everything but the agent's own thinking).
#   scripts/bench_run.sh [ENV]   (default complex_poly)
set -euo pipefail
cd "$(dirname "$0")/.."
ENV=${1:-complex_poly}
BIN=build/harness/cli/horti-bench
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
for jobs in 1 2; do
  echo "== --jobs $jobs"
  "$BIN" run --env "$ENV" --jobs "$jobs" --no-report --db "$TMP/jobs$jobs.sqlite" 2>/dev/null | tail -1
  sqlite3 "$TMP/jobs$jobs.sqlite" "
    with s as (select latency_ms, row_number() over (order by latency_ms) as r,
                      count(*) over () as n from steps)
    select printf('harness overhead per tool call: median %.1f ms, p90 %.1f ms over %d calls',
                  (select latency_ms from s where r = (n + 1) / 2),
                  (select latency_ms from s where r = (9 * n + 9) / 10), (select count(*) from steps));
    select printf('success rate %.1f%% over %d episodes', 100.0 * avg(success), count(*)) from episodes;"
done
