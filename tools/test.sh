#!/usr/bin/env bash
# The project's one test command (README.md "Run the tests"; .ci/run calls exactly this).
# Installs what it needs itself: Rust crates through cargo; Pinocchio, pytest and matplotlib into
# .venv from the pinned tools/requirements.txt, and the Python package by `pip install .`.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
: "${PROPTEST_CASES:=256}"
export PROPTEST_CASES

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --release --all-targets -- -D warnings
cargo clippy --release --lib --features python -- -D warnings
echo "== no import loop in src/, nothing below the scene layer naming it (tools/imports.py)"
python3 tools/imports.py
echo "== cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps
echo "== cargo test --release (PROPTEST_CASES=$PROPTEST_CASES)"
cargo test --release
# Stage 2: the tests marked #[ignore = "... tools/test.sh stage 2"], each several seconds to a
# minute or more in release (whole tracking solves, the stiff explicit reference; tests/README.md).
echo "== long tracking checks (cargo test --release -- --ignored)"
cargo test --release -- --ignored
echo "== Python package (pip install . into .venv, pytest, the paper's figures)"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install --quiet --disable-pip-version-check -r tools/requirements.txt
# The same target directory as cargo's, so the wheel's build reuses the compiled crates.
CARGO_TARGET_DIR="$PWD/target" .venv/bin/pip install --quiet --disable-pip-version-check .
cargo build --release --bin flexlink
FLEXLINK_BIN="$PWD/target/release/flexlink" .venv/bin/python -m pytest -q tests/python
.venv/bin/python examples/python/paper_figures.py --out target/paper_figures
echo "== Pinocchio rigid-limit cross-check (through the package, in one process)"
.venv/bin/python tools/pinocchio_check.py
echo "== all checks passed"
