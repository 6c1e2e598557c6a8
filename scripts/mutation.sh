#!/usr/bin/env bash
# Mutation testing of the Python layer's physics-facing and unit-converting modules with mutmut
# (not part of CI: it is slow; see docs/mutation.md). Needs mutmut in .venv, not a project
# dependency:  .venv/bin/python -m pip install "mutmut==3.10.0"
# Usage: bash scripts/mutation.sh [WORKDIR [MUTANT-NAME-GLOB ...]]
#   WORKDIR defaults to /tmp/wheelflat-mutation; name globs (e.g. 'wheelflat_rs.dynamics.x_simulate*')
#   restrict the run to some functions. MUTATE_MODULES, MUTATE_TESTS and JOBS override the
#   modules mutated, the test files run and the number of parallel mutants.
#
# mutmut imports the mutated code from ./src of the directory it runs in, so the package (with
# its built extension) and the tests are copied into WORKDIR as src/wheelflat_rs and tests; the
# checkout itself is never mutated.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
WORK=${1:-/tmp/wheelflat-mutation}
shift || true
MODULES=${MUTATE_MODULES:-"dynamics _dynamics_params sweeps contact tables geometry"}
TESTS=${MUTATE_TESTS:-"test_contact.py test_contact_errors.py test_contact_properties.py
    test_geometry.py test_tables.py test_table_validation.py test_dynamics.py
    test_dynamics_static.py test_api_closed_forms.py"}

rm -rf "$WORK"
mkdir -p "$WORK/src"
cp -r python/wheelflat_rs "$WORK/src/"
find "$WORK/src" -name __pycache__ -prune -exec rm -rf {} +
cp -r tests "$WORK/"
cp pyproject.toml "$WORK/"
{
    echo "[mutmut]"
    echo "source_paths = src"
    echo "only_mutate ="
    for m in $MODULES; do echo "    src/wheelflat_rs/$m.py"; done
    echo "pytest_add_cli_args_test_selection ="
    for t in $TESTS; do if [ -f "tests/$t" ]; then echo "    tests/$t"; fi; done
    echo "pytest_add_cli_args ="
    echo "    -p"
    echo "    no:cacheprovider"
    echo "    -m"
    echo "    not slow"
    # mutmut's own SIGINT handling takes the signal this test sends to itself.
    echo "    --deselect"
    echo "    tests/test_dynamics.py::test_ctrl_c_stops_a_long_run_with_keyboard_interrupt"
    # Error-message strings are not what these modules compute: their mutants are left out.
    echo "disable_mutation_types ="
    echo "    string"
    # The extension's thread pool does not survive a fork of a process that started it: fork
    # the mutants from a server that has not run the tests.
    echo "process_isolation = forkserver"
} >"$WORK/setup.cfg"
cd "$WORK"
"$ROOT/.venv/bin/mutmut" run --max-children "${JOBS:-2}" "$@" >mutmut-run.log 2>&1 || true
"$ROOT/.venv/bin/python" "$ROOT/scripts/mutation_rates.py" "$ROOT/.venv/bin/mutmut"
