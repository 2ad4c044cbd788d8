#!/usr/bin/env bash
# End-to-end checks of `horti-bench judge`: the labelled set regenerates and the judge agrees with
# at least 95% of its labels with no accept of a cut-off or mostly hidden target; bad sets are
# refused naming the field; contact sheets render.
# Usage: judge_cli_test.sh PATH/TO/horti-bench PATH/TO/labelled-set.json
set -u
BIN=$1
SET=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$(dirname "$0")/check_lib.sh"

check "judge help" 0 "check" -- "$BIN" judge --help
check "labelled set agreement" 0 "accepted although cut off or mostly hidden: 0" -- \
  "$BIN" judge check --set "$SET"
check "missing set" 2 "none.json" -- "$BIN" judge check --set "$TMP/none.json"
echo '{"captures": [{"id": "a", "env": "mono", "source": "expert", "base": [0, 0, 0],
  "arm": [0, 0, 0, 0, 0, 0], "part": "fruit", "label": "maybe"}]}' >"$TMP/bad_label.json"
check "bad label" 2 "captures\[0\].*label.*maybe" -- "$BIN" judge check --set "$TMP/bad_label.json"
echo '{"captures": [{"id": "a", "env": "mono", "source": "expert", "base": [0, 0],
  "arm": [0, 0, 0, 0, 0, 0], "part": "fruit", "label": "accept"}]}' >"$TMP/bad_base.json"
check "bad base" 2 "captures\[0\]" -- "$BIN" judge check --set "$TMP/bad_base.json"
echo '{"captures": [{"id": "a", "env": "mono", "source": "expert", "base": [0, 0, 0],
  "arm": [0, 0, 0, 0, 0, 0], "part": "fruit"}]}' >"$TMP/unlabelled.json"
check "no labelled capture" 2 "no labelled capture" -- "$BIN" judge check --set "$TMP/unlabelled.json"
check "sheet" 0 "1 sheets of 1 captures" -- "$BIN" judge sheet --set "$TMP/unlabelled.json" --out "$TMP/sheets"
if [[ -s $TMP/sheets/sheet_000.png ]] && [[ $(head -c 4 "$TMP/sheets/sheet_000.png" | od -An -c | tr -d ' ') == *PNG* ]]; then
  echo "ok   sheet is a PNG"; passed=$((passed + 1))
else
  echo "FAIL sheet is a PNG"; failed=$((failed + 1))
fi
finish
