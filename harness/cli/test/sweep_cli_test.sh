#!/usr/bin/env bash
# End-to-end checks of `horti-bench sweep`: bad matrices, dry runs of the shipped matrices, a
# small offline sweep killed with SIGKILL while episodes run and resumed with nothing lost or
# duplicated, its comparison, a changed matrix, and the paper's protocol in miniature under
# `report --preset paper`.
# Usage: sweep_cli_test.sh PATH/TO/horti-bench
set -u
BIN=$1
TMP=$(mktemp -d)
SRC=$(cd "$(dirname "$0")/../../.." && pwd)
sweep_pid=
cleanup() {
  [[ -n $sweep_pid ]] && kill -9 "$sweep_pid" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
source "$(dirname "$0")/check_lib.sh"
cd "$TMP" || exit 1

# Bad matrices: one message naming file, field and line; exit 2; nothing written.
cat >bad.yaml <<'EOF'
name: bad
envs: [mono]
prompts: [zero_shot]
models:
  - {label: m, mock: {policy: expert}}
  - {label: m, model: local, base_url: "http://127.0.0.1:9/v1"}
EOF
check "duplicate label" 2 "bad.yaml: models\[1\].label: duplicate label 'm' \(line 6\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
sed -i -e 's/^prompts:.*/prompts: [zero_shot, chatty]/' -e '$d' bad.yaml
check "unknown prompt pack" 2 "bad.yaml: prompts\[1\]: 'chatty' is neither a built-in prompt pack .*\(line 3\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: [mono, jungle]\nbaselines: [expert]\n' >bad.yaml
check "unknown env" 2 "bad.yaml: envs\[1\]: unknown environment 'jungle' .*\(line 2\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: [mono]\nbaselines: [expert, oracle]\n' >bad.yaml
check "unknown agent" 2 "bad.yaml: baselines\[1\]: unknown baseline agent 'oracle' .*\(line 3\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: [mono]\nbaselines: [expert]\nepisodez: 2\n' >bad.yaml
check "unknown key" 2 "bad.yaml: episodez: unknown key \(known: .*\) \(line 4\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: []\nbaselines: [expert]\n' >bad.yaml
check "empty list" 2 "bad.yaml: envs: must not be empty \(line 2\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: [mono]\nprompts: [zero_shot]\nmax_cost_usd: 5\nmodels: [{label: q, model: qwen, base_url: "http://127.0.0.1:9/v1"}]\n' >bad.yaml
check "no price under a cap" 2 "bad.yaml: models\[0\].model: the price table has no price for 'qwen'.*\(line 5\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
printf 'name: bad\nenvs: [mono]\nprompts: [zero_shot]\nmodels: [{label: q, model: qwen, base_url: "http://127.0.0.1:9/v1", api_key_env: HORTI_NO_SUCH_KEY}]\n' >bad.yaml
check "missing API key variable" 2 "bad.yaml: models\[0\].api_key_env: the variable HORTI_NO_SUCH_KEY is not set \(line 4\)" -- "$BIN" sweep bad.yaml --db bad.sqlite
absent "no database after bad matrices" bad.sqlite

# The shipped matrices' dry runs: cells, episode counts, estimates; nothing run or written.
check "example dry run" 0 "example/expert/zero_shot/robot_centric/gt \| mono \| mock-expert \(mock\) \| 2 \| 0 \| 2 " -- "$BIN" sweep "$SRC/sweeps/example.yaml" --dry-run --db dry.sqlite
check "paper dry run" 0 "\| total \| \| \| 528 \| 0 \| 528 \| 7,884 \| 35,478,000 \| 80.42 \|" -- env -u OPENAI_API_KEY "$BIN" sweep "$SRC/sweeps/paper.yaml" --dry-run --db dry.sqlite
check "paper dry run warns of the key" 0 "warning: .*paper.yaml: models\[0\].api_key_env: the variable OPENAI_API_KEY is not set" -- env -u OPENAI_API_KEY "$BIN" sweep "$SRC/sweeps/paper.yaml" --dry-run --db dry.sqlite
check "paper with another model" 0 "paper/qwen/few_shot/polar/noisy \| complex_poly \| Qwen/Qwen2.5-VL-7B-Instruct \| 28 " -- "$BIN" sweep "$SRC/sweeps/paper.yaml" --dry-run --db dry.sqlite --prices /dev/stdin --models '[{label: qwen, model: Qwen/Qwen2.5-VL-7B-Instruct, base_url: "http://127.0.0.1:9/v1"}]' <<<$'version: 1\nmodels:\n  Qwen/Qwen2.5-VL-7B-Instruct: {input_per_mtok: 0, output_per_mtok: 0}'
absent "a dry run writes no database" dry.sqlite

# A small sweep: the expert behind a mock endpoint (at most one request in flight) and a flawed
# mock that declares the task complete at half its decisions, x two prompt packs, on mono's first
# three single-target tasks, two at a time. Killed with SIGKILL while episodes run, then run
# again: it resumes.
cat >small.yaml <<'EOF'
name: small
envs: [mono]
categories: [0]
episodes: 3
prompts: [zero_shot, few_shot]
models:
  - {label: expert, mock: {policy: expert}, max_concurrency: 1}
  - {label: flawed, mock: {policy: expert, flaws: "early_done=0.5", seed: 1}}
jobs: 2
EOF
"$BIN" sweep small.yaml --db small.sqlite >/dev/null 2>&1 &
sweep_pid=$!
finished=0
for _ in $(seq 1 1200); do
  finished=$(sqlite3 small.sqlite "select count(*) from episodes where finished = 1" 2>/dev/null || echo 0)
  running=$(sqlite3 small.sqlite "select count(*) from episodes where finished = 0" 2>/dev/null || echo 0)
  [[ ${finished:-0} -ge 4 && ${running:-0} -ge 1 ]] && break
  sleep 0.05
done
kill -9 "$sweep_pid"
wait "$sweep_pid" 2>/dev/null
sweep_pid=
check "killed mid-way" 0 "^[1-9]" -- sqlite3 small.sqlite "select count(*) from episodes where finished = 0"
check "killed before the end" 0 "^([4-9]|1[01])$" -- sqlite3 small.sqlite "select count(*) from episodes where finished = 1"
"$BIN" sweep small.yaml --db small.sqlite --no-report >resumed.out 2>&1
check "resumed" 0 "sweep small in small.sqlite: 4 cells, 12 episodes selected, ([4-9]|1[01]) already finished, [1-8] run now" -- cat resumed.out
check "the endpoint's limit holds across cells" 0 "mock model expert \(mock-expert on mono, map gt\): [1-9][0-9]* requests, at most 1 at once" -- cat resumed.out
check "every cell has its three tasks once" 0 "^4$" -- sqlite3 small.sqlite "select count(*) from (select run_id from episodes group by run_id having count(*) = 3 and count(distinct task_id) = 3 and sum(finished) = 3)"
check "the same tasks in every cell" 0 "^1$" -- sqlite3 small.sqlite "select count(distinct tasks) from (select group_concat(task_id) as tasks from (select run_id, task_id from episodes order by run_id, task_id) group by run_id)"
check "the killed attempts are kept" 0 "^[1-9]" -- sqlite3 small.sqlite "select count(*) from retried_attempts where termination = 'unfinished'"
check "cells are labelled runs" 0 "^small/expert/few_shot/robot_centric/gt,small/expert/zero_shot/robot_centric/gt,small/flawed/few_shot/robot_centric/gt,small/flawed/zero_shot/robot_centric/gt$" -- sqlite3 small.sqlite "select group_concat(label) from (select label from runs order by label)"
check "run again: nothing left" 0 "12 already finished, 0 run now" -- "$BIN" sweep small.yaml --db small.sqlite --no-report
"$BIN" sweep small.yaml --db small.sqlite >report.md 2>&1
check "the comparison at the end" 0 "\*\*small/expert/zero_shot/robot_centric/gt\*\* \(baseline\)" -- cat report.md
check "the flawed mock is worse" 0 "small/flawed/zero_shot/robot_centric/gt \| SR \(%\) \| 3 \| 100.00 \| [0-9.]+ \| -[1-9][0-9.]* \|" -- cat report.md
check "compare two labels" 0 "small/flawed/few_shot/robot_centric/gt \| SR \(%\) \| 3 \| 100.00 \| [0-9.]+ \| -[1-9]" -- "$BIN" compare --db small.sqlite small/expert/few_shot/robot_centric/gt small/flawed/few_shot/robot_centric/gt
check "compare by label" 0 "\*\*small/expert/few_shot/robot_centric/gt\*\* \(baseline\)" -- "$BIN" compare --db small.sqlite --by label
sed 's/episodes: 3/episodes: 4/' small.yaml >changed.yaml
check "a changed matrix is refused" 2 "changed.yaml: small.sqlite holds sweep 'small' run with another matrix \(changed: episodes changed\)" -- "$BIN" sweep changed.yaml --db small.sqlite --no-report
check "--allow-changed goes on" 0 "16 episodes selected, 12 already finished, 4 run now" -- "$BIN" sweep changed.yaml --db small.sqlite --no-report --allow-changed

# The paper's protocol in miniature (one task per study, env and category 0, the expert behind
# the mock endpoint as the model): `report --preset paper` prints every simulation table.
sed -e 's/^baselines: \[expert\]/baselines: [expert]\ncategories: [0]\nepisodes: 1/' \
  -e 's/episodes_per_category: 7/episodes_per_category: 1/' "$SRC/sweeps/paper.yaml" >paper.yaml
check "paper in miniature" 0 "sweep paper in paper.sqlite: 12 cells, 12 episodes selected" -- "$BIN" sweep paper.yaml --db paper.sqlite --no-report --jobs 2 --models '[{label: expert-mock, mock: {}}]'
"$BIN" report --db paper.sqlite --preset paper >preset.md 2>&1
for table in "Main Results Across All Environments" "Main Results Complex Polyculture Environment" \
  "Main Results Simple Polyculture Environment" "Main Results Monoculture Environment" \
  "Noisy Map Study Results \(Complex Polyculture Environment, Noisy Map, Polar Actions\)" \
  "Noisy Map Study Results \(Complex Polyculture Environment, Noisy Map, Robot-Centric Map\)"; do
  check "preset table: $table" 0 "### $table" -- cat preset.md
done
check "the noisy tables hold the few-shot cells" 0 "Few-Shot VLM \| 1 \| 100.00" -- cat preset.md
check "no episode outside the tables" 1 "" -- grep "in none of these tables" preset.md
check "the preset's SPL takes the expert's runs" 0 "No human run in this table: SPL's reference operator is the expert" -- cat preset.md
check "and is a number" 0 "\| Zero-Shot VLM \| 1 \| 100.00 \| [0-9.]+ ± [0-9.]+ \| [0-9.]+ ± [0-9.]+ \| [0-9]+\.[0-9]+ \|" -- cat preset.md

finish
