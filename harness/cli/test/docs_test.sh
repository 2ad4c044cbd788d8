#!/usr/bin/env bash
# Runs every shell block of the documentation, so that no command shown there can rot.
# Usage: docs_test.sh PATH/TO/horti-bench [FILE.md ...]   (default: README.md, CONTRIBUTING.md,
# docs/*.md of the source tree)
#
# The convention (stated in CONTRIBUTING.md):
# - A block fenced with ```sh is run. Every other fence (```text for output and synopses, ```yaml,
#   ```json) is not.
# - `<!-- not run: REASON -->` on the line right before a ```sh block skips it; the reason is
#   printed and the skipped blocks are counted.
# - Each file's blocks run in order, each in its own `bash -euo pipefail`, in one scratch copy of
#   the source tree (without .git and build directories) that they share, so a block may use what
#   an earlier block of the same file wrote. The directory of horti-bench is first on PATH.
# - A block that fails (or runs past BLOCK_TIMEOUT_S seconds: exit 124) fails the test with its
#   file and line; whatever it left running in the background is stopped when it ends.
# It also checks that every relative link and image of those files names an existing file (and,
# for a link into a Markdown file with #anchor, an existing heading).
set -u
BIN=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
shift
SRC=$(cd "$(dirname "$0")/../../.." && pwd)
BLOCK_TIMEOUT_S=${BLOCK_TIMEOUT_S:-300}
TMP=$(mktemp -d)
pid=
# Stopped from outside (a ctest timeout), the block in flight and what it started stop too.
cleanup() {
  [[ -n $pid ]] && kill -TERM -- "-$pid" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 143' INT TERM

files=("$@")
if ((${#files[@]} == 0)); then
  files=("$SRC/README.md" "$SRC/CONTRIBUTING.md")
  for f in "$SRC"/docs/*.md; do [[ -e $f ]] && files+=("$f"); done
fi

ran=0
skipped=0
failed=0
broken_links=0

# Splits FILE into TMP/blocks/N.sh, writing "N LINE SKIP_REASON" per ```sh block to stdout.
extract() {
  awk -v out="$TMP/blocks" '
    function flush_comment() { pending = "" }
    /^[[:space:]]*<!-- not run: .*-->[[:space:]]*$/ && !in_block {
      pending = $0; sub(/^[[:space:]]*<!-- not run: */, "", pending); sub(/ *-->[[:space:]]*$/, "", pending)
      pending_line = NR; next
    }
    /^[[:space:]]*```/ && !in_block {
      # A fence may be indented (a block inside a list item): strip that indentation from its lines.
      indent = match($0, /[^[:space:]]/) - 1
      lang = substr($0, indent + 4); sub(/[[:space:]].*/, "", lang)
      in_block = 1
      if (lang == "sh") {
        n++; file = out "/" n ".sh"; printf "" > file
        reason = (pending != "" && pending_line == NR - 1) ? pending : ""
        printf "%d %d %s\n", n, NR, reason
        runnable = 1
      } else {
        runnable = 0
      }
      flush_comment(); next
    }
    /^[[:space:]]*```[[:space:]]*$/ && in_block { in_block = 0; if (runnable) close(file); runnable = 0; next }
    in_block && runnable { line = $0; if (substr(line, 1, indent) ~ /^[[:space:]]*$/) line = substr(line, indent + 1); print line > file; next }
    !in_block && !/^[[:space:]]*$/ { flush_comment() }
  ' "$1"
}

# The anchors of FILE's headings, as GitHub makes them: lower case, punctuation dropped, spaces
# to hyphens.
anchors() {
  awk '/^[[:space:]]*```/ { in_block = !in_block; next } !in_block && /^#+ / { sub(/^#+ /, ""); print }' "$1" |
    tr '[:upper:]' '[:lower:]' | sed -E 's/[^a-z0-9 _-]//g; s/ /-/g'
}

# Relative links and images, [text](path) or [text](path#anchor), outside code blocks: the file
# must exist, and the anchor must be one of a Markdown file's headings.
check_links() {
  local md=$1 dir line target path anchor
  dir=$(dirname "$md")
  awk '/^[[:space:]]*```/ { in_block = !in_block; next } !in_block { print NR "\t" $0 }' "$md" |
    grep -oE '^[0-9]+|\]\([^)[:space:]]+' | awk '/^[0-9]+$/ { line = $0; next } { print line "\t" substr($0, 3) }' |
    while IFS=$'\t' read -r line target; do
      case $target in http://* | https://* | mailto:*) continue ;; esac
      path=${target%%#*}
      anchor=
      [[ $target == *"#"* ]] && anchor=${target#*#}
      local file=$dir/$path
      [[ -z $path ]] && file=$md
      if [[ ! -e $file ]]; then
        echo "FAIL ${md#"$SRC"/}:$line: link to '$target': no such file"
        echo broken >>"$TMP/broken"
      elif [[ -n $anchor && $file == *.md ]] && ! anchors "$file" | grep -qxF -- "$anchor"; then
        echo "FAIL ${md#"$SRC"/}:$line: link to '$target': no such heading in $path"
        echo broken >>"$TMP/broken"
      fi
    done
}

for md in "${files[@]}"; do
  rel=${md#"$SRC"/}
  check_links "$md"
  rm -rf "$TMP/blocks" "$TMP/work"
  mkdir -p "$TMP/blocks" "$TMP/work"
  # The scratch copy of the source tree: the docs' commands are written from the repository root.
  (cd "$SRC" && tar --exclude=./.git --exclude='./build*' -cf - .) | (cd "$TMP/work" && tar -xf -)
  while read -r n line reason; do
    if [[ -n $reason ]]; then
      echo "skip $rel:$line: $reason"
      skipped=$((skipped + 1))
      continue
    fi
    start=$(date +%s.%N)
    # timeout makes itself a process group leader: the block and whatever it started in the
    # background share its group, which is stopped when the block ends.
    (
      cd "$TMP/work" || exit 1
      PATH="$(dirname "$BIN"):$PATH" exec timeout "$BLOCK_TIMEOUT_S" bash -euo pipefail "$TMP/blocks/$n.sh" >"$TMP/out" 2>&1 </dev/null
    ) &
    pid=$!
    wait $pid
    rc=$?
    kill -TERM -- "-$pid" 2>/dev/null  # what the block left running (a mock server, say)
    pid=
    took=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
    if [[ $rc -eq 0 ]]; then
      echo "ok   $rel:$line (${took} s)"
      ran=$((ran + 1))
    else
      why="exited with $rc"
      [[ $rc -eq 124 ]] && why="ran past ${BLOCK_TIMEOUT_S} s"
      echo "FAIL $rel:$line: the block $why after ${took} s; its last output:"
      tail -20 "$TMP/out" | sed 's/^/    /'
      failed=$((failed + 1))
    fi
  done < <(extract "$md")
done
[[ -e $TMP/broken ]] && broken_links=$(wc -l <"$TMP/broken")

echo "$ran blocks ran, $failed failed, $skipped skipped (marked not run), $broken_links broken links"
[[ $failed -eq 0 && $broken_links -eq 0 && $ran -gt 0 ]]
