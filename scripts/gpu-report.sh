#!/usr/bin/env bash
# GPU report: on a machine with a real GPU (or lavapipe), calibrates the texture-unit rule of
# every GPU backend and format (printed first), runs the wgpu backend's GPU tests with
# a missing adapter made a failure, the conformance suite for the GPU backends, and the
# sampling benchmark, then prints the figures: per path and format the measured difference to
# the CPU references, and throughput as ratios to a plain 2D texture on the same device.
#
#   scripts/gpu-report.sh [--quick]      (--quick: no benchmark)
#
# Output folder: $OUT if set (the device machines collect it), else target/gpu-report.
# Exit status: non-zero when a test or conformance run fails.
set -u -o pipefail
cd "$(dirname "$0")/.."

out="${OUT:-target/gpu-report}"
mkdir -p "$out"
quick=0
[ "${1:-}" = "--quick" ] && quick=1
export MESHCOLORS_REQUIRE_GPU=1
# Mesa warns when XDG_RUNTIME_DIR is unset; a private one silences it.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR="$(mktemp -d)"
    chmod 700 "$XDG_RUNTIME_DIR"
fi
status=0

echo "== adapter"
if command -v vulkaninfo >/dev/null; then
    vulkaninfo --summary 2>/dev/null | grep -E "deviceName|driverName|driverInfo|apiVersion" | tee "$out/adapter.txt"
fi

echo "== calibration: the texture-unit rule each GPU backend and format follows"
cargo run --release -q -p meshcolors-conformance -- --calibrate 2>"$out/calibration.log" \
    | grep -v "^cpu" | tee "$out/calibration.txt" || status=1

echo "== wgpu backend tests (MESHCOLORS_REQUIRE_GPU=1)"
cargo test --release -p meshcolors-wgpu -- --nocapture >"$out/tests.log" 2>&1 || status=1
grep -E "test result|running on|^software |^hardware |render " "$out/tests.log" | grep -v "^test " || true
grep -E "FAILED|panicked" "$out/tests.log" && status=1

echo "== conformance (wgpu, wgpu-render, vulkan, vulkan-render where registered)"
conf=target/release/meshcolors-conformance
[ -n "${CARGO_TARGET_DIR:-}" ] && conf="$CARGO_TARGET_DIR/release/meshcolors-conformance"
if cargo build --release -p meshcolors-conformance >"$out/conformance-build.log" 2>&1; then
    "$conf" --list | tee "$out/backends.txt"
    for b in wgpu wgpu-render vulkan vulkan-render; do
        if grep -qE "^  $b: available" "$out/backends.txt"; then
            "$conf" --backend "$b" --out "$out/conformance-$b" -q 2>&1 \
                | tee "$out/conformance-$b.txt" || status=1
        fi
    done
else
    echo "conformance build failed: see $out/conformance-build.log"
    status=1
fi

if [ "$quick" = 0 ]; then
    echo "== sampling throughput (ratios to a plain texture on the same device)"
    cargo bench -p meshcolors-wgpu --bench gpu_sampling >"$out/bench.log" 2>&1 || status=1
    # The ratio table follows the "device:" line.
    sed -n '/^device:/,$p' "$out/bench.log"
fi

echo "== report in $out (status $status)"
exit $status
