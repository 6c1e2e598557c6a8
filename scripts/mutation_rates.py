"""Kill rate per module from ``mutmut results --all true``, run in the mutation work directory.

Usage: python mutation_rates.py MUTMUT [NAME-GLOB ...]
Killed: a selected test failed (or timed out) with the mutant in place. Survived: every selected
test passed, or no selected test reaches the mutated function ("no tests"). Mutants not run
("not checked", e.g. outside the globs of a restricted run) are left out. With globs, only the
mutants whose names match one of them count.
"""

import collections
import fnmatch
import subprocess
import sys

mutmut, globs = sys.argv[1], sys.argv[2:]
out = subprocess.run(
    [mutmut, "results", "--all", "true"], capture_output=True, text=True, check=True
).stdout
counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
for line in out.splitlines():
    name, sep, status = line.strip().rpartition(": ")
    if not sep or not name.startswith("wheelflat_rs."):
        continue
    if globs and not any(fnmatch.fnmatchcase(name, g) for g in globs):
        continue
    counts[name.split(".")[1]][status.strip()] += 1
print(f"{'module':<10} {'killed':>7} {'survived':>9} {'no tests':>9} {'rate':>7}")
for module, c in sorted(counts.items()):
    killed = c["killed"] + c["timeout"]
    total = killed + c["survived"] + c["no tests"]
    if total:
        print(
            f"{module:<10} {killed:>7} {c['survived']:>9} {c['no tests']:>9} {killed / total:>7.1%}"
        )
other = {s for c in counts.values() for s in c} - {"killed", "timeout", "survived", "no tests"}
if other:
    print(
        "not counted:",
        ", ".join(f"{s} ({sum(c[s] for c in counts.values())})" for s in sorted(other)),
    )
