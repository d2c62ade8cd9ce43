#!/usr/bin/env bash
# The project's one test command (README.md "Run the tests"; .ci/run calls exactly this).
# Installs what it needs itself: Rust crates through cargo, Pinocchio into .venv from the pinned
# tools/requirements.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
: "${PROPTEST_CASES:=256}"
export PROPTEST_CASES

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --release --all-targets -- -D warnings
echo "== cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps
echo "== cargo test --release (PROPTEST_CASES=$PROPTEST_CASES)"
cargo test --release
# Stage 2: the tests marked #[ignore = "... tools/test.sh stage 2"], each several seconds to a
# minute or more in release (whole tracking solves, the stiff explicit reference; tests/README.md).
echo "== long tracking checks (cargo test --release -- --ignored)"
cargo test --release -- --ignored
echo "== Pinocchio rigid-limit cross-check"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install --quiet --disable-pip-version-check -r tools/requirements.txt
cargo build --release --bin flexlink
.venv/bin/python tools/pinocchio_check.py --flexlink target/release/flexlink
echo "== all checks passed"
