#!/usr/bin/env bash
# Mutation testing of the Rust core with cargo-mutants (not part of CI: it is slow; see
# docs/mutation.md). Needs cargo-mutants, not a project dependency:
#   cargo install cargo-mutants --locked
# Usage: bash scripts/mutants.sh [WORKDIR [FILE ...]]
#   WORKDIR defaults to /tmp/wheelflat-mutants; FILEs (paths in the repository) default to the
#   physics-facing modules below. Results: WORKDIR/out/mutants.out/{caught,missed,timeout,
#   unviable}.txt, and the kill rate per file printed at the end. MUTANTS_TIMEOUT (s, default
#   120) bounds one mutant's test run; a mutant that runs past it counts as killed.
#
# The core is cloned into WORKDIR and mutated there in place (the checkout is never touched),
# built with the `mutants` profile (opt-level 1, 256 codegen units, incremental: a mutant
# rebuilds in a second or two, and the tests run as fast as at opt-level 3), and tested with
# cargo-nextest.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
WORK=${1:-/tmp/wheelflat-mutants}
shift || true
if [ "$#" -eq 0 ]; then
    set -- crates/wheelflat-core/src/contact/hertz.rs crates/wheelflat-core/src/contact/material.rs \
        crates/wheelflat-core/src/contact/influence/love.rs crates/wheelflat-core/src/track/support.rs
fi
rm -rf "$WORK"
git clone -q "$ROOT" "$WORK/src"
cd "$WORK/src"
files=()
for f in "$@"; do files+=(-f "$f"); done
cargo mutants --in-place -p wheelflat-core "${files[@]}" --profile mutants --test-tool nextest \
    --timeout "${MUTANTS_TIMEOUT:-120}" -o "$WORK/out" >"$WORK/mutants-run.log" 2>&1 || true
cd "$WORK/out/mutants.out"
python3 - "$@" <<'PY'
import collections, sys
counts = collections.defaultdict(collections.Counter)
for kind in ("caught", "missed", "timeout", "unviable"):
    for line in open(f"{kind}.txt"):
        counts[line.split(":")[0]][kind] += 1
print(f"{'file':60} {'killed':>7} {'missed':>7} {'unviable':>8} {'rate':>7}")
for f, c in sorted(counts.items()):
    killed = c["caught"] + c["timeout"]
    viable = killed + c["missed"]
    rate = 100.0 * killed / viable if viable else float("nan")
    print(f"{f:60} {killed:7d} {c['missed']:7d} {c['unviable']:8d} {rate:6.1f}%")
PY
