#!/usr/bin/env bash
# End-to-end checks of `horti-bench tasks ...` and `horti-bench run`: suites, the prompt parser,
# a run into SQLite, resume after kill -9, determinism across worker counts, and bad input.
# Usage: tasks_run_cli_test.sh PATH/TO/horti-bench PATH/TO/shared
set -u
BIN=$1
SHARED=${2:-}
RELEASE=$SHARED/seed/authors-release
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$(dirname "$0")/check_lib.sh"
SRC=$(cd "$(dirname "$0")/../../.." && pwd)

# Suites and the parser.
check "generate" 0 "wrote .*: 8 tasks for mono" -- "$BIN" tasks generate --env mono --counts 2,2,2,2 --seed 7 --out "$TMP/mono.json"
check "generate again" 0 "" -- "$BIN" tasks generate --env mono --counts 2,2,2,2 --seed 7 --out "$TMP/mono2.json"
same "generate is deterministic" "$TMP/mono.json" "$TMP/mono2.json"
check "show" 0 "mono-c3-02  \[category 3" -- "$BIN" tasks show "$TMP/mono.json"
check "generate bad counts" 2 "--counts: expected n0,n1,n2,n3" -- "$BIN" tasks generate --env mono --counts 1,2 --out "$TMP/bad.json"
absent "no suite after bad counts" "$TMP/bad.json"
check "generate no tasks" 2 "--counts: must ask for 1..500 tasks" -- "$BIN" tasks generate --env mono --counts 0,0,0,0 --out "$TMP/bad.json"
check "default suite regenerates" 0 "" -- "$BIN" tasks generate --env simple_poly --out "$TMP/simple_poly.json"
same "committed simple_poly suite" "$TMP/simple_poly.json" "$SRC/tasks/suites/simple_poly.json"
sed 's/"part": "leaf"/"part": "root"/' "$TMP/mono.json" >"$TMP/edited.json"
check "invalid edit rejected" 2 "edited.json: tasks\[[0-9]+\].inspection\[[0-9]+\].part: unknown value \"root\"" -- "$BIN" tasks rehash "$TMP/edited.json"
sed 's/"prompt": "/"prompt": "Now: /' "$TMP/mono.json" >"$TMP/reworded.json"
check "edited suite rejected" 2 "reworded.json: content_hash: is [0-9a-f]+ but the content hashes to" -- "$BIN" tasks show "$TMP/reworded.json"
check "rehash accepts an edit" 0 "content hash" -- "$BIN" tasks rehash "$TMP/reworded.json"
check "reworded suite loads" 0 "suite mono" -- "$BIN" tasks show "$TMP/reworded.json"
check "parse" 0 "category 3 .*3 navigation \+ 6 inspection" -- "$BIN" tasks parse "Navigate to three tomato plants and take two pictures from each: one of a green tomato and one of a ripe tomato."
check "parse json" 0 "\"attribute\": \"ripe\"" -- "$BIN" tasks parse --json "Go to two tomato plants and photograph a ripe tomato on each"
check "parse unannotated" 2 "cannot annotate .* confidently: .*flowers" -- "$BIN" tasks parse "Go to a tomato plant and photograph a flower."
if [[ -f $RELEASE/unique_tasks_prompts.json ]]; then
  mkdir -p "$TMP/authors"
  check "import authors' suites" 0 "annotated 194 of 197 prompts" -- "$BIN" tasks import-seed --prompts "$RELEASE/unique_tasks_prompts.json" --summaries "$RELEASE/human_tasks_summary.yaml" --out "$TMP/authors"
  check "authors' suite loads" 0 "suite authors_complex_poly \(authors" -- "$BIN" tasks show "$TMP/authors/authors_complex_poly.json"
else
  echo "skip authors' suites: $RELEASE not found"
fi
check "import bad dir" 2 "--out: directory '$TMP/nowhere' does not exist" -- "$BIN" tasks import-seed --prompts x --summaries y --out "$TMP/nowhere"

# Runs: the results database, resume after kill -9, workers, bad input.
check "run help" 0 "--resume" -- "$BIN" run --help
check "run unknown env" 2 "unknown environment 'jungle'" -- "$BIN" run --env jungle --db "$TMP/x.sqlite"
check "run bad category" 2 "--category: must be 0..3, got 7" -- "$BIN" run --env mono --category 7 --db "$TMP/x.sqlite"
check "run bad map" 2 "--map: '$TMP/nomap.json' is neither gt, noisy nor an existing file" -- "$BIN" run --env mono --map "$TMP/nomap.json" --db "$TMP/x.sqlite"
check "run suite of another env" 2 "mono.json: env: the suite is for 'mono' but --env is 'complex_poly'" -- "$BIN" run --env complex_poly --suite "$TMP/mono.json" --db "$TMP/x.sqlite"
absent "no db after bad input" "$TMP/x.sqlite"
RUN=("$BIN" run --env complex_poly --agent random --category 1 --episodes 8 --no-report)
check "uninterrupted run" 0 "8 run now" -- "${RUN[@]}" --db "$TMP/full.sqlite"
check "second run refused" 2 "already holds run 1 with 8 finished episodes .* add --resume" -- "${RUN[@]}" --db "$TMP/full.sqlite"
check "resume of a finished run" 0 "8 already finished, 0 run now" -- "${RUN[@]}" --db "$TMP/full.sqlite" --resume
# Kill the run once two episodes are stored, then resume it.
"${RUN[@]}" --db "$TMP/killed.sqlite" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 300); do
  n=$(sqlite3 "$TMP/killed.sqlite" "select count(*) from episodes where finished_at is not null" 2>/dev/null || echo 0)
  [[ ${n:-0} -ge 2 ]] && break
  sleep 0.05
done
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
check "killed run left unfinished work" 0 "^[0-7]$" -- sqlite3 "$TMP/killed.sqlite" "select count(*) from episodes where finished_at is not null"
check "resume after kill -9" 0 "already finished, [1-8] run now" -- "${RUN[@]}" --db "$TMP/killed.sqlite" --resume
Q="select task_id, repeat, termination, success, tool_calls, printf('%.6f', traveled_m), printf('%.6f', completion) from episodes where finished_at is not null order by task_id, repeat"
sqlite3 "$TMP/full.sqlite" "$Q" >"$TMP/full.txt"
sqlite3 "$TMP/killed.sqlite" "$Q" >"$TMP/killed.txt"
same "resumed run equals the uninterrupted one" "$TMP/full.txt" "$TMP/killed.txt"
check "no duplicate episodes" 0 "^8$" -- sqlite3 "$TMP/killed.sqlite" "select count(*) from episodes"
check "two workers" 0 "8 run now" -- "${RUN[@]}" --db "$TMP/jobs2.sqlite" --jobs 2
sqlite3 "$TMP/jobs2.sqlite" "$Q" >"$TMP/jobs2.txt"
same "two workers give the same episodes" "$TMP/full.txt" "$TMP/jobs2.txt"
check "steps are stored" 0 "^[1-9][0-9]*$" -- sqlite3 "$TMP/full.sqlite" "select count(*) from steps"
check "report from the run" 0 "Single Plant - Multiple Target \| Random \| 8" -- "$BIN" report --db "$TMP/full.sqlite"
# The selection is not the run's identity: another category or more episodes extend the run.
PARTS=("$BIN" run --env mono --agent random --no-report --db "$TMP/parts.sqlite")
check "a category-0 run" 0 "run 1 in .*: 2 episodes selected, 0 already finished, 2 run now" -- "${PARTS[@]}" --category 0 --episodes 2
check "a category-3 run extends it" 0 "run 1 in .*: 1 episodes selected, 0 already finished, 1 run now" -- "${PARTS[@]}" --category 3 --episodes 1
check "more episodes extend it" 0 "run 1 in .*: 3 episodes selected, 2 already finished, 1 run now" -- "${PARTS[@]}" --category 0 --episodes 3
check "the same selection again is refused" 2 "already holds run 1 with 4 finished episodes .* add --resume" -- "${PARTS[@]}" --category 3 --episodes 1
check "category 0 reports" 0 "Single Plant - Single Target \| Random \| 3 " -- "$BIN" report --db "$TMP/parts.sqlite"
check "category 3 reports" 0 "Multiple Plant - Multiple Target \| Random \| 1 " -- "$BIN" report --db "$TMP/parts.sqlite"
# The supervisor is: another one is another run.
check "the run prints its configuration" 0 "configuration: agent random, mode robot_centric, map gt, supervisor acknowledge, early stop after 9 calls" -- "${PARTS[@]}" --category 0 --episodes 1 --supervisor acknowledge
check "another supervisor is another run" 0 "^2$" -- sqlite3 "$TMP/parts.sqlite" "select count(*) from runs"
check "run bad supervisor" 2 "--supervisor: unknown supervisor 'boss' \(known: judge, acknowledge\)" -- "$BIN" run --env mono --supervisor boss --db "$TMP/x.sqlite"
# The judge is not lenient: random tool calls complete (almost) nothing on a whole default suite.
check "random agent on a whole suite" 0 "60 run now" -- "$BIN" run --env simple_poly --agent random --jobs 2 --no-report --db "$TMP/random.sqlite"
check "random SR <= 5%" 0 "^[0-3]$" -- sqlite3 "$TMP/random.sqlite" "select sum(success) from episodes"

# The VLM agent end to end, offline: the expert plays the model behind a loopback endpoint.
"$BIN" mock-vlm --policy expert --env complex_poly --port 0 >"$TMP/port.txt" 2>"$TMP/mock.err" &
mock=$!
for _ in $(seq 1 600); do [[ -s $TMP/port.txt ]] && break; sleep 0.1; done
PORT=$(head -1 "$TMP/port.txt")
VLM=("$BIN" run --env complex_poly --agent vlm --model mock-vlm --category 0 --no-report --db "$TMP/vlm.sqlite")
check "vlm against the expert endpoint" 0 "20 run now" -- "${VLM[@]}" --base-url "http://127.0.0.1:$PORT/v1" --llm-mode record
kill $mock; wait $mock 2>/dev/null
# Through HTTP, the VLM agent and the runner reproduce the expert's own episodes exactly.
check "the expert directly" 0 "20 run now" -- "$BIN" run --env complex_poly --category 0 --no-report --db "$TMP/expert.sqlite"
QE="select task_id, termination, success, tool_calls, printf('%.9f', traveled_m), printf('%.9f', completion) from episodes order by task_id"
sqlite3 "$TMP/expert.sqlite" "$QE" >"$TMP/expert.txt"
sqlite3 "$TMP/vlm.sqlite" "$QE" >"$TMP/vlm.txt"
same "vlm over HTTP equals the expert" "$TMP/expert.txt" "$TMP/vlm.txt"
check "vlm SR >= 90% on category 0" 0 "^(1[89]|20)$" -- sqlite3 "$TMP/vlm.sqlite" "select sum(success) from episodes"
# A database of VLM runs only: SPL from the expert's shipped references, never 0 for want of them.
check "vlm-only report has real SPL" 0 "\| Single Plant - Single Target \| Zero-Shot VLM \| 20 \| [0-9.]+ \| [0-9.]+ ± [0-9.]+ \| [0-9.]+ ± [0-9.]+ \| (9[0-9]|100)\.[0-9]+ \|" -- "$BIN" report --db "$TMP/vlm.sqlite"
check "vlm-only report names the references" 0 "from the expert's shipped references \(ground-truth map\), where the database has no expert run of the task: tasks/suites/complex_poly.references.json [0-9]+" -- "$BIN" report --db "$TMP/vlm.sqlite"
check "model calls recorded" 0 "^[1-9][0-9]+$" -- sqlite3 "$TMP/vlm.sqlite" "select count(*) from model_calls"
# Replay with the endpoint gone: the same episodes, bit for bit.
check "replay offline" 0 "20 run now" -- "${VLM[@]}" --base-url "http://127.0.0.1:9/v1" --llm-mode replay
Q2="select task_id, termination, tool_calls, printf('%.9f', traveled_m), printf('%.9f', completion) from episodes where run_id = %d order by task_id"
sqlite3 "$TMP/vlm.sqlite" "$(printf "$Q2" 1)" >"$TMP/rec.txt"
sqlite3 "$TMP/vlm.sqlite" "$(printf "$Q2" 2)" >"$TMP/rep.txt"
same "replay reproduces the recorded episodes" "$TMP/rec.txt" "$TMP/rep.txt"
S2="select s.idx, s.tool, s.arguments_json, s.result_text from steps s join episodes e on e.id = s.episode_id where e.run_id = %d order by e.task_id, s.idx"
sqlite3 "$TMP/vlm.sqlite" "$(printf "$S2" 1)" >"$TMP/rec_steps.txt"
sqlite3 "$TMP/vlm.sqlite" "$(printf "$S2" 2)" >"$TMP/rep_steps.txt"
same "replay reproduces every step" "$TMP/rec_steps.txt" "$TMP/rep_steps.txt"
check "replay miss is an infrastructure error" 0 "infra_error" -- "$BIN" run --env complex_poly --agent vlm --model other-model --category 0 --episodes 1 --llm-mode replay --base-url "http://127.0.0.1:9/v1" --db "$TMP/vlm.sqlite"

# The model server goes down: its episodes end in infra_error, are not scored, and --resume runs
# them again once it is back (same URL), keeping the faulted attempts.
start_mock() {
  "$BIN" mock-vlm --policy expert --env complex_poly --port "$1" >"$TMP/port2.txt" 2>>"$TMP/mock2.err" &
  mock=$!
  for _ in $(seq 1 600); do [[ -s $TMP/port2.txt ]] && break; sleep 0.1; done
}
start_mock 0
PORT2=$(head -1 "$TMP/port2.txt")
kill $mock; wait $mock 2>/dev/null
DOWN=("$BIN" run --env complex_poly --agent vlm --model mock-vlm --category 0 --episodes 3 --no-report --max-attempts 1 --base-url "http://127.0.0.1:$PORT2/v1" --db "$TMP/outage.sqlite")
check "server down: faults recorded" 0 "3 episodes of run 1 ended in infra_error, sim_error or cost_cap" -- "${DOWN[@]}"
check "faults are the only outcome" 0 "^infra_error\|3$" -- sqlite3 "$TMP/outage.sqlite" "select termination, count(*) from episodes group by termination"
check "without --resume the run is refused" 2 "add --resume" -- "${DOWN[@]}"
: >"$TMP/port2.txt"
start_mock "$PORT2"
check "resume runs the faulted episodes again" 0 "3 of them had ended without a scored outcome" -- "${DOWN[@]}" --resume
kill $mock; wait $mock 2>/dev/null
check "faulted attempts kept" 0 "^3$" -- sqlite3 "$TMP/outage.sqlite" "select count(*) from retried_attempts where termination = 'infra_error' and error != ''"
check "no fault left" 0 "^0$" -- sqlite3 "$TMP/outage.sqlite" "select count(*) from episodes where termination in ('infra_error', 'sim_error')"
sqlite3 "$TMP/outage.sqlite" "$QE" >"$TMP/outage.txt"
sqlite3 "$TMP/expert.sqlite" "attach '$TMP/outage.sqlite' as o; ${QE/order by/where task_id in (select task_id from o.episodes) order by}" >"$TMP/expert3.txt"
same "the re-run episodes equal the expert's" "$TMP/expert3.txt" "$TMP/outage.txt"
check "resume again runs nothing" 0 "3 already finished, 0 run now" -- "${DOWN[@]}" --resume

# The spending cap: at $0.01 a call (the mock reports 1000 prompt tokens a call), a $0.15 cap stops
# the run in its second or third episode; the cut episode is not scored, and --resume with a higher
# cap finishes the run with the same episodes as the expert's.
printf 'version: 1\nmodels:\n  mock-vlm: {input_per_mtok: 10, output_per_mtok: 0}\n' >"$TMP/prices.yaml"
check "a cap needs a price" 2 "--max-cost-usd: the price table \(built in\) has no price for model 'mock-vlm'" -- "${DOWN[@]/outage.sqlite/nocap.sqlite}" --max-cost-usd 1
absent "no db without a price" "$TMP/nocap.sqlite"
: >"$TMP/port2.txt"
start_mock 0
PORT3=$(head -1 "$TMP/port2.txt")
CAP=("$BIN" run --env complex_poly --agent vlm --model mock-vlm --category 0 --episodes 5 --no-report --base-url "http://127.0.0.1:$PORT3/v1" --prices "$TMP/prices.yaml" --db "$TMP/cap.sqlite")
check "the cap stops the run" 0 "reached its spending cap \(--max-cost-usd 0.15\): 1 episodes stopped as cost_cap \(not scored\), [1-3] not begun" -- "${CAP[@]}" --max-cost-usd 0.15
check "one episode cut, none after it" 0 "^1\|[1-3]$" -- sqlite3 "$TMP/cap.sqlite" "select sum(termination = 'cost_cap'), count(*) from episodes"
check "the spend stayed at the cap" 0 "^1[4-6]$" -- sqlite3 "$TMP/cap.sqlite" "select (select sum(prompt_tokens) from episodes) / 1000"
check "resume with a higher cap" 0 "1 of them had ended without a scored outcome" -- "${CAP[@]}" --max-cost-usd 10 --resume
kill $mock; wait $mock 2>/dev/null
sqlite3 "$TMP/cap.sqlite" "$QE" >"$TMP/cap.txt"
sqlite3 "$TMP/expert.sqlite" "attach '$TMP/cap.sqlite' as o; ${QE/order by/where task_id in (select task_id from o.episodes) order by}" >"$TMP/expert5.txt"
check "five episodes" 0 "^5$" -- sqlite3 "$TMP/cap.sqlite" "select count(*) from episodes where termination != 'cost_cap'"
same "the capped run, resumed, equals the expert's" "$TMP/expert5.txt" "$TMP/cap.txt"

finish
