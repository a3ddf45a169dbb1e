#!/usr/bin/env bash
# Usage: scripts/check-gpu-tests.sh LOG PASS
# Fails unless, for every crate .ci/gpu-tests.expected lists for PASS, at least that many
# distinct GPU tests logged "ran" in LOG (MESHCOLORS_GPU_TEST_LOG) without also logging
# "skipped". Prints the counts and every skip with its reason.
set -euo pipefail
log="$1"
pass="$2"
expected="$(dirname "$0")/../.ci/gpu-tests.expected"
[ -f "$log" ] || { echo "check-gpu-tests: no log $log: no GPU test ran at all"; exit 1; }
status=0
while read -r p crate want; do
  [ "$p" = "$pass" ] || continue
  ran=$(awk -F'\t' -v c="$crate" '$2 == c && $1 == "ran" {print $3}' "$log" | sort -u)
  skip=$(awk -F'\t' -v c="$crate" '$2 == c && $1 == "skipped" {print $3}' "$log" | sort -u)
  n=$(comm -23 <(printf '%s\n' "$ran" | sed '/^$/d') <(printf '%s\n' "$skip" | sed '/^$/d') | wc -l)
  echo "gpu tests on $pass, $crate: $n ran (at least $want expected)"
  if [ "$n" -lt "$want" ]; then
    echo "FAILED: fewer $crate GPU tests ran on $pass than expected"
    status=1
  fi
done < <(grep -v '^#' "$expected" | sed '/^\s*$/d')
awk -F'\t' '$1 == "skipped" {printf "  skipped: %s %s: %s\n", $2, $3, $4}' "$log" | sort -u
exit $status
