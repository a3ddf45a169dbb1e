#!/usr/bin/env bash
# Usage: scripts/device-pass.sh gl|swiftshader
# Runs the GPU tests (meshcolors-wgpu, meshcolors-vulkan) and the conformance suite on one more
# device, on the build the main pass made (only environment variables differ):
#   gl           wgpu's GL backend on Mesa llvmpipe (EGL), the Vulkan driver hidden;
#   swiftshader  Google's SwiftShader Vulkan (Debian's chromium package ships it).
# The device is checked by name (MESHCOLORS_EXPECT_ADAPTER), the backends that must be
# available are listed (MESHCOLORS_REQUIRE_GPU), the GPU tests that ran are counted against
# .ci/gpu-tests.expected, and the tests declared in .ci/known-failures for this device must
# fail (each is run on its own; one that passes fails this script: remove its line).
set -euo pipefail
cd "$(dirname "$0")/.."
pass="$1"
case "$pass" in
  gl)
    export VK_ICD_FILENAMES=/nonexistent
    export WGPU_BACKEND=gl
    export MESHCOLORS_EXPECT_ADAPTER=Gl
    # No Vulkan here (wgpu-render reads f32 bits back through Rgba32Uint targets).
    export MESHCOLORS_REQUIRE_GPU=wgpu
    ;;
  swiftshader)
    icd=$(dpkg -L chromium chromium-common 2>/dev/null | grep 'vk_swiftshader_icd.json$' | head -1 || true)
    [ -n "$icd" ] || { echo "device-pass: no vk_swiftshader_icd.json (apt-get install chromium)"; exit 1; }
    export VK_ICD_FILENAMES="$icd"
    export MESHCOLORS_EXPECT_ADAPTER=SwiftShader
    export MESHCOLORS_REQUIRE_GPU=1
    ;;
  *) echo "usage: $0 gl|swiftshader"; exit 2 ;;
esac
target="${CARGO_TARGET_DIR:-target}"
log="$target/gpu-tests-$pass.log"
rm -f "$log"
export MESHCOLORS_GPU_TEST_LOG="$PWD/$log"

skips=()
known=()
while IFS=$'\t' read -r p crate test reason; do
  [ "$p" = "$pass" ] || continue
  skips+=(--skip "$test")
  known+=("$crate $test")
done < <(grep -v '^#' .ci/known-failures | sed '/^\s*$/d')

echo "== $pass: GPU tests"
cargo test -p meshcolors-wgpu -p meshcolors-vulkan -- "${skips[@]}"
bash scripts/check-gpu-tests.sh "$log" "$pass"
for k in "${known[@]}"; do
  read -r crate test <<<"$k"
  echo "== $pass: known failure $crate::$test (must fail)"
  # Not logged: the count is of the tests that must pass. It must fail as a test (its
  # `... FAILED` line), not by failing to build or by not existing.
  out=$(env -u MESHCOLORS_GPU_TEST_LOG cargo test -p "meshcolors-$crate" -- --exact "$test" 2>&1 || true)
  if ! grep -q "^test $test \.\.\. FAILED" <<<"$out"; then
    if grep -q "^test $test \.\.\. ok" <<<"$out"; then
      echo "FAILED: $crate::$test passes on $pass: remove it from .ci/known-failures"
    else
      echo "FAILED: $crate::$test did not run on $pass:"
      tail -20 <<<"$out"
    fi
    exit 1
  fi
done
echo "== $pass: conformance suite"
cargo run --release -p meshcolors-conformance -- -q --out "$target/conformance-$pass"
