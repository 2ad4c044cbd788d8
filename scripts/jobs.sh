# Sourced by setup.sh and test.sh. horti_jobs prints the number of compile jobs: $JOBS when set,
# else one per core, but no more than free memory holds (about 1.5 GiB for the largest translation
# unit or link step).
horti_jobs() {
  if [[ -n "${JOBS:-}" ]]; then
    echo "$JOBS"
    return
  fi
  local jobs mem_kib by_memory
  jobs=$(nproc)
  mem_kib=$(awk '/^MemAvailable:/ {print $2}' /proc/meminfo 2>/dev/null || true)
  if [[ -n "$mem_kib" ]]; then
    by_memory=$((mem_kib / (1536 * 1024)))
    if ((by_memory < 1)); then by_memory=1; fi
    if ((by_memory < jobs)); then jobs=$by_memory; fi
  fi
  echo "$jobs"
}
