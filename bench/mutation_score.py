"""The mutation score of `make mutants`: killed mutants over the non-equivalent ones, per module.

Reads mutmut's results (``mutants/**/*.py.meta``) and the reviewed equivalent mutants
(``bench/mutants/*.txt``: one mutant name a line, then ``#`` and why it cannot change
behaviour). A mutant counts as killed when a test failed, timed out or crashed on it; one
that no test covers counts as surviving. Prints a table per module, the surviving mutants that
are not written down as equivalent (to kill or review), and the equivalents that no longer
exist.

    python bench/mutation_score.py [--mutants mutants] [--target 0.9]

Exits 1 when the overall score is below the target.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from pathlib import Path

# mutmut's exit codes (mutmut.stats.status_by_exit_code), as they count here.
KILLED_CODES = {1, 3, 24, -24, 36, 152, 255, -6, -9, -11}  # a crash (abort, segfault) is caught too
SKIPPED_CODES = {34, 37}
EQUIVALENTS = Path(__file__).parent / "mutants"


def read_results(mutants_dir: Path) -> dict[str, tuple[str, int | None]]:
    """Every mutant's source file and exit code (None: not run yet), by its mutmut name."""
    results: dict[str, tuple[str, int | None]] = {}
    for meta in sorted(mutants_dir.rglob("*.py.meta")):
        module = meta.relative_to(mutants_dir).with_suffix("").as_posix()
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            results[name] = (module, code)
    if not results:
        raise SystemExit(f"no mutmut results under {mutants_dir}: run `make mutants` first")
    return results


def read_equivalents(folder: Path = EQUIVALENTS) -> dict[str, str]:
    """The reviewed equivalent mutants and the reason written beside each."""
    equivalents: dict[str, str] = {}
    for path in sorted(folder.glob("*.txt")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            name, _, reason = line.partition("#")
            name = name.strip()
            if not name:
                continue
            if not reason.strip():
                raise SystemExit(f"{path}:{number}: {name} has no reason after '#'")
            equivalents[name] = reason.strip()
    return equivalents


def classify(code: int | None, equivalent: bool) -> str:
    if code is None:
        return "not run"
    if code in SKIPPED_CODES:
        return "skipped"
    if code in KILLED_CODES:
        return "killed"
    return "equivalent" if equivalent else "survived"


def outcomes(
    results: dict[str, tuple[str, int | None]], equivalents: dict[str, str]
) -> dict[str, tuple[str, str]]:
    """Every mutant's source file and outcome, by its name."""
    return {
        name: (module, classify(code, name in equivalents))
        for name, (module, code) in results.items()
    }


def score(outcome_by_name: dict[str, tuple[str, str]]) -> dict[str, Counter]:
    """Counts of each outcome per source file (and "all")."""
    counts: dict[str, Counter] = defaultdict(Counter)
    for module, outcome in outcome_by_name.values():
        counts[module][outcome] += 1
        counts["all"][outcome] += 1
    return counts


def ratio(counter: Counter) -> float:
    scored = counter["killed"] + counter["survived"]
    return counter["killed"] / scored if scored else 1.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--mutants", type=Path, default=Path("mutants"))
    parser.add_argument("--target", type=float, default=0.9)
    args = parser.parse_args(argv)
    results = read_results(args.mutants)
    equivalents = read_equivalents()
    outcome_by_name = outcomes(results, equivalents)
    counts = score(outcome_by_name)

    print("| module | mutants | killed | equivalent | survived | not run | score |")
    print("|---|---|---|---|---|---|---|")
    for module in sorted(counts, key=lambda m: (m == "all", m)):
        c = counts[module]
        total = sum(c.values())
        print(
            f"| {module} | {total} | {c['killed']} | {c['equivalent']} | {c['survived']} "
            f"| {c['not run']} | {ratio(c):.1%} |"
        )
    survivors = sorted(n for n, (_, outcome) in outcome_by_name.items() if outcome == "survived")
    stale = sorted(set(equivalents) - set(results))
    killed = sorted(n for n in equivalents if outcome_by_name.get(n, ("", ""))[1] == "killed")
    if survivors:
        print(f"\n{len(survivors)} surviving mutants (`mutmut show NAME`):")
        print("\n".join(f"  {name}" for name in survivors))
    if stale:
        print(f"\n{len(stale)} equivalents in bench/mutants/ that mutmut no longer makes:")
        print("\n".join(f"  {name}" for name in stale))
    if killed:
        print(f"\n{len(killed)} equivalents in bench/mutants/ that a test kills (not equivalent):")
        print("\n".join(f"  {name}" for name in killed))
    return 0 if ratio(counts["all"]) >= args.target else 1


if __name__ == "__main__":
    sys.exit(main())
