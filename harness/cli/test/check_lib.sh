# Helpers shared by the CLI test scripts: `check` runs a command and compares its exit code and
# output with what a user should see; `absent` asserts that a failing command wrote nothing.
# Source it after setting nothing; it defines `passed` and `failed` counters and `finish`.
passed=0
failed=0

check() {  # check NAME EXPECTED_RC PATTERN -- command...
  local name=$1 want_rc=$2 pattern=$3
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [[ $rc -ne $want_rc ]]; then
    echo "FAIL $name: exit $rc, expected $want_rc"; echo "$out" | head -5; failed=$((failed + 1)); return
  fi
  if [[ -n $pattern ]] && ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL $name: output lacks /$pattern/"; echo "$out" | head -5; failed=$((failed + 1)); return
  fi
  echo "ok   $name"
  passed=$((passed + 1))
}

absent() {  # absent NAME FILE
  if [[ -e $2 ]]; then echo "FAIL $1: $2 was written"; failed=$((failed + 1)); else echo "ok   $1"; passed=$((passed + 1)); fi
}

same() {  # same NAME FILE_A FILE_B: byte-identical files
  if cmp -s "$2" "$3"; then echo "ok   $1"; passed=$((passed + 1)); else echo "FAIL $1: $2 and $3 differ"; failed=$((failed + 1)); fi
}

finish() {
  echo "$passed passed, $failed failed"
  [[ $failed -eq 0 ]]
}
