#!/usr/bin/env bash
# The browser pass: meshcolors-wgpu built for wasm32 runs the canonical scenes' sample runs on
# headless Chromium's WebGPU (SwiftShader inside Chromium here) and diffs them against the CPU
# reference (web/tests/browser.rs, meshcolors-web). Fails when the page gets no WebGPU adapter:
# nothing is skipped.
#
# Installs only what is missing: the wasm32-unknown-unknown target, Debian's chromium and
# chromium-driver (as root), and wasm-bindgen-cli at the version of the wasm-bindgen crate in
# Cargo.lock (the runner and the crate must agree; built once, minutes, kept in ~/.cargo/bin).
#
# Environment: CHROMIUM (default /usr/bin/chromium), CHROMEDRIVER (default
# /usr/bin/chromedriver), WASM_BINDGEN_TEST_TIMEOUT (seconds for the whole test, default 900).
set -euo pipefail
cd "$(dirname "$0")/.."

chromium="${CHROMIUM:-/usr/bin/chromium}"
export CHROMEDRIVER="${CHROMEDRIVER:-/usr/bin/chromedriver}"

if [ ! -x "$chromium" ] || [ ! -x "$CHROMEDRIVER" ]; then
  need=()
  for p in chromium chromium-driver; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
  done
  if [ ${#need[@]} -gt 0 ]; then
    echo "== installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${need[@]}"
  fi
fi
[ -x "$chromium" ] || { echo "browser-pass: no chromium at $chromium" >&2; exit 1; }
[ -x "$CHROMEDRIVER" ] || { echo "browser-pass: no chromedriver at $CHROMEDRIVER" >&2; exit 1; }

rustup target list --installed | grep -qx wasm32-unknown-unknown ||
  rustup target add wasm32-unknown-unknown

# The runner must be the wasm-bindgen version the test links against.
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[" ]/, "", $0); sub(/^version=/, "", $0); print; exit }' Cargo.lock)
[ -n "$want" ] || { echo "browser-pass: no wasm-bindgen in Cargo.lock" >&2; exit 1; }
have=$(wasm-bindgen-test-runner --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$want" ]; then
  echo "== installing wasm-bindgen-cli $want (have: ${have:-none}); takes minutes"
  # Not --locked: the CLI's own lock file may name versions the registry no longer offers.
  cargo install -q wasm-bindgen-cli --version "$want"
fi

# Chromium as the test runner starts it: headless (the runner adds --headless), WebGPU on
# (--enable-unsafe-webgpu: Linux Chromium ships WebGPU behind it; with no GPU the adapter is
# SwiftShader's Vulkan inside Chromium; --enable-webgpu-developer-features: the adapter's
# description is filled in, else it is empty and the device cannot be named), no sandbox (CI runs as root, which the sandbox
# refuses), no network use and a fresh profile (the CI machine has no network).
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
mkdir -p target
export WASM_BINDGEN_TEST_WEBDRIVER_JSON="$PWD/target/browser-pass-webdriver.json"
cat >"$WASM_BINDGEN_TEST_WEBDRIVER_JSON" <<EOF
{
  "goog:chromeOptions": {
    "binary": "$chromium",
    "args": [
      "--enable-unsafe-webgpu",
      "--enable-webgpu-developer-features",
      "--no-sandbox",
      "--disable-gpu-sandbox",
      "--disable-dev-shm-usage",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--no-first-run",
      "--user-data-dir=$profile"
    ]
  }
}
EOF
export WASM_BINDGEN_TEST_TIMEOUT="${WASM_BINDGEN_TEST_TIMEOUT:-900}"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner

echo "== browser pass: canonical sample runs on the WebGPU of $("$chromium" --version 2>/dev/null)"
# Release: the CPU references (f32 filter, gold, texture-unit model) run in the page too.
cargo test -p meshcolors-web --target wasm32-unknown-unknown --release --test browser -- --nocapture
