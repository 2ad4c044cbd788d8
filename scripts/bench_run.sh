#!/usr/bin/env bash
# The episode runner's benchmark: the expert on an env's default suite with --jobs 1 and --jobs 2
# (wall time, episodes per minute, peak RSS per worker) and the harness overhead per tool call
# (median and 90th percentile of the steps' latency: the tool, the judge and the image encoding,
# everything but the agent's own thinking). The two settings alternate for ROUNDS rounds (the
# machine's speed drifts between runs); the throughput ratio is taken from each setting's fastest.
#   scripts/bench_run.sh [ENV] [ROUNDS]   (default complex_poly, 2)
set -euo pipefail
cd "$(dirname "$0")/.."
ENV=${1:-complex_poly}
ROUNDS=${2:-2}
BIN=build/harness/cli/horti-bench
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
declare -A best
for round in $(seq 1 "$ROUNDS"); do
  for jobs in 1 2; do
    db="$TMP/round${round}_jobs$jobs.sqlite"
    echo "== round $round, --jobs $jobs"
    line=$("$BIN" run --env "$ENV" --jobs "$jobs" --no-report --db "$db" 2>/dev/null | grep ' run now in ')
    echo "$line"
    sqlite3 "$db" "
      with s as (select latency_ms, row_number() over (order by latency_ms) as r,
                        count(*) over () as n from steps)
      select printf('harness overhead per tool call: median %.1f ms, p90 %.1f ms over %d calls',
                    (select latency_ms from s where r = (n + 1) / 2),
                    (select latency_ms from s where r = (9 * n + 9) / 10), (select count(*) from steps));
      select printf('success rate %.1f%% over %d episodes', 100.0 * avg(success), count(*)) from episodes;"
    wall=$(sed -E 's/.* run now in ([0-9.]+) s.*/\1/' <<<"$line")
    if [[ -z "${best[$jobs]:-}" ]] || awk "BEGIN{exit !($wall < ${best[$jobs]})}"; then best[$jobs]=$wall; fi
  done
done
awk -v a="${best[1]}" -v b="${best[2]}" \
  'BEGIN{printf "fastest: --jobs 1 %.1f s, --jobs 2 %.1f s; --jobs 2 gives %.2fx the throughput of --jobs 1\n", a, b, a / b}'
