#!/usr/bin/env bash
# The whole test suite: what the README's test command and .ci/run run.
#   1. formatting check
#   2. every Rust test (core unit/property tests, MovingAI sample, CLI, HTTP
#      integration, end-to-end), built once in release and reused below
#      (the viewer test drives Debian's headless Chromium, installed here)
#   3. schemathesis against the running release server (scripts/schemathesis.sh)
#   4. container files validated (compose spec, hadolint) and the release
#      binary the image would contain answers /healthz
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== browser for the viewer test"
bash scripts/install-browser.sh

echo "== cargo test (release)"
cargo test --release --locked --workspace

echo "== schemathesis (schema fuzzing against the release server)"
bash scripts/schemathesis.sh

echo "== containers"
bash scripts/check-containers.sh

echo "test.sh: all checks passed"
