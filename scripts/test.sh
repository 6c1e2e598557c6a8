#!/usr/bin/env bash
# The whole test suite: builds the extension into .venv, runs the Rust and Python linters and tests.
# Usage: bash scripts/test.sh [extra pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
VPY=.venv/bin/python
"$VPY" -m pip install --quiet --disable-pip-version-check "maturin>=1.8,<2"

echo "== build the extension (profile ci) and install the package with its test extras"
"$VPY" -m maturin develop --quiet --profile ci --extras test

echo "== rust: fmt, clippy"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --profile ci --quiet -- -D warnings

# Once per instruction set this CPU has (WHEELFLAT_SIMD forces the dispatch), so that a CPU
# without AVX-512 is tested on every machine; the build is shared, only the runs repeat.
LEVELS=$("$VPY" -c "import wheelflat_rs._core as c; print(' '.join(c.SIMD_LEVELS))")
for level in $LEVELS; do
    echo "== rust: tests, WHEELFLAT_SIMD=$level"
    WHEELFLAT_SIMD=$level cargo test --workspace --exclude wheelflat-py --profile ci --quiet
done

echo "== python: ruff"
"$VPY" -m ruff check python tests benches examples
"$VPY" -m ruff format --check python tests benches examples

echo "== docs: sphinx, warnings are errors"
DOCS_OUT=$(mktemp -d)
trap 'rm -rf "$DOCS_OUT"' EXIT
"$VPY" -m sphinx -W --keep-going -q -b html docs "$DOCS_OUT"

echo "== python: pytest"
set +e
"$VPY" -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests: that is a failure" >&2
    exit 1
fi
if [ "$rc" -ne 0 ]; then
    exit "$rc"
fi

# The Python checks against closed forms once more at every other instruction set this CPU has
# (the run above used the one the dispatch picks).
AUTO=$("$VPY" -c "import wheelflat_rs._core as c; print(c.SIMD_LEVEL)")
for level in $LEVELS; do
    if [ "$level" = "$AUTO" ]; then
        continue
    fi
    echo "== python: closed forms, WHEELFLAT_SIMD=$level"
    set +e
    WHEELFLAT_SIMD=$level "$VPY" -m pytest -q -p no:cacheprovider \
        tests/test_api_closed_forms.py tests/test_dynamics_static.py
    rc=$?
    set -e
    if [ "$rc" -ne 0 ]; then
        echo "closed-form tests failed (or collected nothing, rc $rc) at WHEELFLAT_SIMD=$level" >&2
        exit 1
    fi
done
