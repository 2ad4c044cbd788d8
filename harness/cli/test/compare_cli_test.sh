#!/usr/bin/env bash
# `horti-bench compare` as a user runs it: two labelled runs on the same tasks, every output format
# and the chart, the direction of the difference, determinism, pairing with the authors' released
# episodes (when ../shared/seed is present), and clear errors for bad input.
#   compare_cli_test.sh BIN SHARED_DIR
set -uo pipefail
BIN=$1
SHARED=${2:-}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$(dirname "$0")/check_lib.sh"
DB=$TMP/results.sqlite

check "expert, labelled" 0 "8 run now" -- "$BIN" run --env mono --episodes 8 --jobs 2 --label expert-a --no-report --db "$DB"
check "random, labelled" 0 "8 run now" -- "$BIN" run --env mono --episodes 8 --agent random --label random --no-report --db "$DB"
check "the label is stored" 0 "^expert-a\|random$" -- sqlite3 "$DB" "select group_concat(label, '|') from runs"
check "report --by label" 0 "Results, label random" -- "$BIN" report --db "$DB" --by label

check "compare md" 0 "\| random \| SR \(%\) \| 8 \| 100\.00 \| 0\.00 \| -100\.00 \* \|" -- "$BIN" compare --db "$DB" expert-a random
check "compare names the baseline" 0 "\*\*expert-a\*\* \(baseline\): 8 episodes; run 1: expert" -- "$BIN" compare --db "$DB" expert-a random
check "compare by run id" 0 "\| run 2 \| Tool calls \|" -- "$BIN" compare --db "$DB" 1 2
check "compare --by agent" 0 "\| random \| SR \(%\) \| 8 \|" -- "$BIN" compare --db "$DB" --by agent --baseline expert
check "compare leaderboard" 0 "\| 1 \| expert-a \(baseline\) \| 8 \| 100\.00 \|" -- "$BIN" compare --db "$DB" expert-a random
"$BIN" compare --db "$DB" expert-a random --format json --out "$TMP/a.json" 2>/dev/null
"$BIN" compare --db "$DB" expert-a random --format json --out "$TMP/b.json" 2>/dev/null
same "compare is deterministic" "$TMP/a.json" "$TMP/b.json"
check "json parses" 0 "-100" -- python3 -c "import json,sys; j=json.load(open('$TMP/a.json')); print(j['slices'][0]['metrics']['sr']['difference'])"
check "csv" 0 "^all,expert-a,random,sr,1,8,8,100,0,-100," -- "$BIN" compare --db "$DB" expert-a random --format csv
check "latex" 0 "begin\{tabular\}" -- "$BIN" compare --db "$DB" expert-a random --format latex
if "$BIN" compare --db "$DB" expert-a random --chart "$TMP/c.png" >/dev/null 2>"$TMP/chart.err"; then
  check "png chart" 0 "PNG image data" -- file "$TMP/c.png"
  check "svg chart" 0 "<svg" -- bash -c "'$BIN' compare --db '$DB' expert-a random --chart '$TMP/c.svg' >/dev/null 2>&1 && head -c 400 '$TMP/c.svg'"
elif grep -q "this build draws no charts" "$TMP/chart.err"; then
  echo "SKIP charts: built without Cairo"
else
  echo "FAIL chart: $(cat "$TMP/chart.err")"; failed=$((failed + 1))
fi

# Bad input: a clear error, exit 2, nothing written.
check "unknown label" 2 "has no run labelled 'nope'" -- "$BIN" compare --db "$DB" expert-a nope
check "unknown run id" 2 "has no run 9" -- "$BIN" compare --db "$DB" 1 9
check "one variant" 2 "give two or more run ids or labels" -- "$BIN" compare --db "$DB" expert-a
check "--by and names" 2 "--by: names the variants itself" -- "$BIN" compare --db "$DB" --by agent expert-a random
check "bad baseline" 2 "--baseline: 'human' is no value of agent \(values: expert, random\)" -- "$BIN" compare --db "$DB" --by agent --baseline human
check "bad chart name" 2 "--chart: must name a .png or .svg file" -- "$BIN" compare --db "$DB" expert-a random --chart "$TMP/c.jpg"
absent "bad chart writes nothing" "$TMP/c.jpg"
check "too few resamples" 2 "--resamples: must be in \[1000, 1000000\], got 5" -- "$BIN" compare --db "$DB" expert-a random --resamples 5
check "no database" 2 "no such results database" -- "$BIN" compare --db "$TMP/none.sqlite" 1 2
check "numeric label refused" 2 "--label: must not be a plain number" -- "$BIN" run --env mono --episodes 1 --label 42 --db "$DB"
# The same tasks twice in one variant: name the runs instead.
check "expert again, same label, other seed" 0 "2 run now" -- "$BIN" run --env mono --episodes 2 --seed 7 --label expert-a --no-report --db "$DB"
check "a label over two runs of one task" 2 "holds two episodes of mono/mono-c0-01#0/gt/robot_centric \(runs 1 and 3\)" -- "$BIN" compare --db "$DB" expert-a random

# Mock models of known skill through the real VLM path: the expert behind the endpoint against
# the same expert with a seeded flaw (it declares the task done too early), and that flawed model
# against itself with another seed (an A/A comparison).
start_mock() {  # start_mock PORTFILE ARGS...: prints the mock's pid
  local portfile=$1
  shift
  "$BIN" mock-vlm --policy expert --env mono "$@" --port 0 >"$portfile" 2>>"$TMP/mock.err" &
  local pid=$!
  for _ in $(seq 1 600); do [[ -s $portfile ]] && break; sleep 0.1; done
  echo "$pid"
}
MDB=$TMP/mock.sqlite
VLM=(run --env mono --category 0 --jobs 2 --agent vlm --model mock-vlm --no-report --db "$MDB")
m0=$(start_mock "$TMP/p0")
check "expert mock" 0 "20 run now" -- "$BIN" "${VLM[@]}" --label expert-mock --base-url "http://127.0.0.1:$(head -1 "$TMP/p0")/v1"
kill "$m0"; wait "$m0" 2>/dev/null
m1=$(start_mock "$TMP/p1" --flaw early_done=0.15 --seed 1)
check "flawed mock, seed 1" 0 "20 run now" -- "$BIN" "${VLM[@]}" --label flawed-1 --base-url "http://127.0.0.1:$(head -1 "$TMP/p1")/v1"
kill "$m1"; wait "$m1" 2>/dev/null
m2=$(start_mock "$TMP/p2" --flaw early_done=0.15 --seed 2)
check "flawed mock, seed 2" 0 "20 run now" -- "$BIN" "${VLM[@]}" --label flawed-2 --base-url "http://127.0.0.1:$(head -1 "$TMP/p2")/v1"
kill "$m2"; wait "$m2" 2>/dev/null
"$BIN" compare --db "$MDB" expert-mock flawed-1 --format json --out "$TMP/true.json" 2>/dev/null
"$BIN" compare --db "$MDB" flawed-1 flawed-2 --format json --out "$TMP/aa.json" 2>/dev/null
SR='import json,sys; m=json.load(open(sys.argv[1]))["slices"][0]["metrics"]["sr"]; print(m["difference"] < 0, m["significant"], m["mcnemar"]["only_baseline"], m["mcnemar"]["only_candidate"])'
check "a true difference is found, the right way" 0 "^True True [0-9]+ 0$" -- python3 -c "$SR" "$TMP/true.json"
check "A/A: no difference flagged" 0 "^(True|False) False " -- python3 -c "$SR" "$TMP/aa.json"

# The authors' released episodes as one side, paired by their task ids on the suite built from
# their prompts, and labelled as measured in another simulator.
SEED=$SHARED/seed/authors-release
if [[ -n $SHARED && -f $SEED/vlm_tasks_summary.yaml ]]; then
  ADB=$TMP/authors.sqlite
  "$BIN" import-seed --human "$SEED/human_tasks_summary.yaml" --vlm "$SEED/vlm_tasks_summary.yaml" --db "$ADB" >/dev/null
  mkdir -p "$TMP/suites"
  "$BIN" tasks import-seed --prompts "$SEED/unique_tasks_prompts.json" --summaries "$SEED/human_tasks_summary.yaml" --out "$TMP/suites" >/dev/null
  check "expert on the authors' suite" 0 "6 run now" -- "$BIN" run --env mono --suite "$TMP/suites/authors_mono.json" --episodes 6 --jobs 2 --label ours --no-report --db "$ADB"
  VLM_RUN=$(sqlite3 "$ADB" "select id from runs where agent = 'vlm' and mode = 'robot_centric' and map = 'gt' and few_shot = 0")
  check "paired with the authors' GPT-4.1" 0 "\| ours \| SR \(%\) \| [1-6] \|" -- "$BIN" compare --db "$ADB" "$VLM_RUN" ours --env mono
  check "said to be another simulator" 0 "the authors' released episodes, measured in their simulator" -- "$BIN" compare --db "$ADB" "$VLM_RUN" ours --env mono
else
  echo "SKIP authors' release: $SEED not found"
fi

finish
