#!/usr/bin/env bash
# Picks real tip captures of an expert run for the README's judge examples: two the judge accepted,
# one too small and one off-centre, written to docs/images/judge_*.jpg with their ground truth.
# Usage: scripts/make_judge_examples.sh [path/to/horti-bench]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build/harness/cli/horti-bench}
D=docs/images
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$B" run --env complex_poly --category 1 --no-report --db "$TMP/run.sqlite" >/dev/null 2>&1
DB=$TMP/run.sqlite
# Plant objects in a capture with their share of the image and whether their centroid is central.
OBJECTS="select c.id as capture, json_extract(o.value, '$.part') as part,
                json_extract(o.value, '$.color') as color,
                json_extract(o.value, '$.pixels') / 307200.0 as share,
                abs(json_extract(o.value, '$.centroid_dx_px')) <= 192 and
                abs(json_extract(o.value, '$.centroid_dy_px')) <= 144 as central
         from captures c, json_each(c.ground_truth_json, '$.objects') o"
ACHIEVED="select c.id from captures c join subgoals g on g.episode_id = c.episode_id and g.step = c.step
          where g.kind = 'inspection' and g.state = 'achieved'"
pick() {  # pick NAME SQL_SELECTING_CAPTURE_IDS
  local id
  id=$(sqlite3 "$DB" "$2 limit 1")
  [[ -n $id ]] || { echo "no capture for $1"; return; }
  sqlite3 "$DB" "select writefile('$D/judge_$1.jpg', b.bytes) from captures c join blobs b on b.sha256 = c.blob_sha256 where c.id = $id" >/dev/null
  echo "judge_$1.jpg: $(sqlite3 "$DB" "select g.description from captures c join subgoals g on g.episode_id = c.episode_id where c.id = $id and g.kind = 'inspection' order by abs(coalesce(g.step, 1e9) - c.step) limit 1")"
  sqlite3 "$DB" "with o as ($OBJECTS) select printf('  %s %s %.1f%% %s', part, color, 100 * share, case when central then 'central' else 'off-centre' end) from o where capture = $id order by share desc limit 3"
}
pick accepted "$ACHIEVED order by c.id"
pick accepted2 "$ACHIEVED order by c.id desc"
pick small "with o as ($OBJECTS) select capture from o where capture not in ($ACHIEVED) group by capture having max(share) < 0.03 and max(share) > 0.005 order by capture"
pick offcentre "with o as ($OBJECTS) select capture from o where capture not in ($ACHIEVED) group by capture having max(case when share >= 0.03 and not central then 1 else 0 end) = 1 and max(case when share >= 0.03 and central then 1 else 0 end) = 0 order by capture"
