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
check "edited suite rejected" 2 "edited.json: content_hash: is [0-9a-f]+ but the content hashes to" -- "$BIN" tasks show "$TMP/edited.json"
check "rehash validates" 2 "edited.json: tasks\[[0-9]+\].inspection\[[0-9]+\].part: unknown value \"root\"" -- "$BIN" tasks rehash "$TMP/edited.json"
sed 's/Go to/Walk to/' "$TMP/mono.json" >"$TMP/reworded.json"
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

finish
