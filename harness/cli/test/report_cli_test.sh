#!/usr/bin/env bash
# End-to-end checks of `horti-bench import-seed` and `horti-bench report`: exit codes, messages,
# that bad input writes nothing, and that the paper preset reproduces the paper's first row.
# Usage: report_cli_test.sh PATH/TO/horti-bench PATH/TO/shared
set -u
BIN=$1
SHARED=${2:-}
RELEASE=$SHARED/seed/authors-release
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$(dirname "$0")/check_lib.sh"

check "report help" 0 "--spl-reference" -- "$BIN" report --help
check "import help" 0 "--human" -- "$BIN" import-seed --help
check "missing db" 2 "no such results database" -- "$BIN" report --db "$TMP/none.sqlite"
absent "no db created by report" "$TMP/none.sqlite"
echo "not a database at all, just some text that is long enough to have a header" >"$TMP/text.sqlite"
check "text file as db" 2 "text.sqlite: not a SQLite database" -- "$BIN" report --db "$TMP/text.sqlite"
check "bad format" 2 "format" -- "$BIN" report --db "$TMP/text.sqlite" --format html
check "bad --by" 2 "by" -- "$BIN" report --db "$TMP/text.sqlite" --by colour
check "import nothing" 2 "give at least one" -- "$BIN" import-seed --db "$TMP/x.sqlite"
absent "no db after import of nothing" "$TMP/x.sqlite"

cat >"$TMP/bad.yaml" <<'YAML'
- agent_mode: navigation_manipulation_mode_v3
  completeness_score: 100
  environment_name: greenhouse42
YAML
check "bad authors file" 2 "bad.yaml: \[0\]\.environment_name: unknown world 'greenhouse42'" -- \
  "$BIN" import-seed --vlm "$TMP/bad.yaml" --db "$TMP/bad.sqlite"
absent "no db after bad authors file" "$TMP/bad.sqlite"
check "missing authors file" 2 "nothing.yaml: cannot read" -- "$BIN" import-seed --human "$TMP/nothing.yaml" --db "$TMP/bad.sqlite"
absent "no db after missing authors file" "$TMP/bad.sqlite"

if [[ -f $RELEASE/human_tasks_summary.yaml ]]; then
  check "import seed" 0 "read 573 episodes, added 573" -- "$BIN" import-seed \
    --human "$RELEASE/human_tasks_summary.yaml" --vlm "$RELEASE/vlm_tasks_summary.yaml" --db "$TMP/seed.sqlite"
  check "import again adds nothing" 0 "added 0" -- "$BIN" import-seed \
    --human "$RELEASE/human_tasks_summary.yaml" --vlm "$RELEASE/vlm_tasks_summary.yaml" --db "$TMP/seed.sqlite"
  check "paper preset" 0 "\| Single Plant - Single Target \| Human \| 62 \| 91.94 \| 9.53 ± 3.15 \| 96.27 ± 15.36 \| 90.32 \|" -- \
    "$BIN" report --db "$TMP/seed.sqlite" --preset paper
  check "paper preset latex" 0 "& Zero-Shot VLM & 60 & 86.67 & 11.33\\\$\\\\pm\\\$3.04 & 96.72\\\$\\\\pm\\\$11.24 & 60.84" -- \
    "$BIN" report --db "$TMP/seed.sqlite" --preset paper --format latex
  check "preset with --ci" 2 "--ci: cannot be combined with --preset" -- "$BIN" report --db "$TMP/seed.sqlite" --preset paper --ci
  "$BIN" report --db "$TMP/seed.sqlite" --preset paper --format csv >"$TMP/a.csv"
  "$BIN" report --db "$TMP/seed.sqlite" --preset paper --format csv >"$TMP/b.csv"
  check "csv deterministic" 0 "" -- cmp "$TMP/a.csv" "$TMP/b.csv"
  check "by mode with intervals" 0 "Results, mode polar" -- "$BIN" report --db "$TMP/seed.sqlite" --by mode --ci --spl-reference paper
  check "out file" 0 "wrote" -- "$BIN" report --db "$TMP/seed.sqlite" --out "$TMP/report.md"
  check "out file content" 0 "Results, all values of env" -- cat "$TMP/report.md"
  check "out dir missing" 2 "does not exist" -- "$BIN" report --db "$TMP/seed.sqlite" --out "$TMP/nodir/r.md"
  echo "version: 1
models: {gpt-4.1: {input_per_mtok: 2, output_per_mtok: 8, cached: 1}}" >"$TMP/prices.yaml"
  check "bad price table" 2 "prices.yaml: models.gpt-4.1.cached: unknown key" -- \
    "$BIN" report --db "$TMP/seed.sqlite" --prices "$TMP/prices.yaml"
  if command -v sqlite3 >/dev/null; then
    check "plain sqlite3 query" 0 "^573$" -- sqlite3 "$TMP/seed.sqlite" "SELECT count(*) FROM episodes WHERE finished = 1"
  fi
else
  echo "skip the authors' release checks: $RELEASE is absent"
fi

echo "report_cli_test: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
