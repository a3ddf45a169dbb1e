#!/usr/bin/env bash
# Fuzz smoke run: every cargo-fuzz target in fuzz/ for a short time each (FUZZ_SECONDS,
# default 20), seeded with the inputs kept in fuzz/regressions/<target>/ and the corpus in
# fuzz/corpus/<target>/ (kept between runs, not committed).
#
# Exit status: non-zero when a target crashes (libFuzzer leaves the input in
# fuzz/artifacts/<target>/: copy it to fuzz/regressions/<target>/ to keep it as a test), or
# when the build fails. The fuzz targets need a nightly toolchain (sanitizer flags); without
# one the script says so, runs the stable mutation harness and the regression replay instead,
# and exits 0 when they pass.
#
# Logs: ${CARGO_TARGET_DIR:-target}/fuzz-smoke/<target>.log (the full libFuzzer output).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
secs="${FUZZ_SECONDS:-20}"
logs="${CARGO_TARGET_DIR:-$root/target}/fuzz-smoke"

stable_fallback() {
  cargo test -p meshcolors --test mutation
  cargo test -p meshcolors-conformance --test suite fuzz_regressions
}

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz-smoke: no nightly toolchain (cargo +nightly fails): the cargo-fuzz targets cannot"
  echo "fuzz-smoke: build; running the mutation harness and the regression replay instead"
  stable_fallback
  exit 0
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install --locked cargo-fuzz
fi

mkdir -p "$logs"
cd fuzz
echo "== building the fuzz targets (nightly, sanitizer flags)"
cargo +nightly fuzz build -O
status=0
for t in $(cargo +nightly fuzz list); do
  mkdir -p "corpus/$t" "regressions/$t"
  log="$logs/$t.log"
  echo "== fuzz $t for ${secs}s (log: $log)"
  if cargo +nightly fuzz run -O "$t" "corpus/$t" "regressions/$t" -- \
      -max_total_time="$secs" -print_final_stats=1 >"$log" 2>&1; then
    # The run's totals: executions, speed, peak memory, new units, corpus size.
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' "$log" || true
    echo "corpus/$t: $(find "corpus/$t" -type f | wc -l) inputs"
  else
    status=1
    echo "FAILED: $t crashed or did not build; the end of its log:"
    tail -n 60 "$log"
    ls -1 "artifacts/$t" 2>/dev/null | sed "s|^|  fuzz/artifacts/$t/|" || true
  fi
done
exit $status
