#!/usr/bin/env python3
"""The results page's table from the lines of bench/run.sh: per model and operation, the median
over rounds of Pinocchio's one configuration, torqued's one configuration and its batch of
4096 per configuration (ns), and the median of each round's ratio torqued / Pinocchio. With
several builds in the file, one table per build, then each build against the first (the
median of the rounds' ratios of the two builds' times).

    bench/tables.py bench/results/FILE.jsonl
"""
import json
import statistics
import sys
from collections import defaultdict

OPS = [
    ("rnea", "rnea_ns", "inverse dynamics (RNEA)"),
    ("gravity", "gravity_ns", "gravity"),
    ("mass-matrix", "crba_ns", "mass matrix (CRBA)"),
    ("nle", "nle_ns", "nonlinear effects"),
    ("forward", "aba_ns", "forward dynamics (Pinocchio: ABA)"),
]


def main(path):
    lines = [json.loads(l) for l in open(path) if l.strip()]
    header = lines[0]
    pinocchio = defaultdict(dict)  # (name, round) -> line
    torqued = {}  # (build, name, round, op, batch) -> ns
    dofs = {}
    for line in lines[1:]:
        key = (line["name"], line["round"])
        if "pinocchio" in line:
            pinocchio[key] = line["pinocchio"]
            dofs[line["name"]] = line["pinocchio"]["dof"]
        else:
            t = line["torqued"]
            torqued[(line.get("build", ""),) + key + (t["op"], t["batch"])] = t["ns_per_config"]
    print(f"{header['date']}, commit {header['commit']}, {header['machine']} "
          f"({header['cores']} cores, widest vector unit {header['widest']}); "
          f"ns per configuration, medians over rounds; ratio = torqued / Pinocchio, "
          f"the median of the rounds' own ratios.\n")
    builds = list(dict.fromkeys(k[0] for k in torqued))
    names = list(dict.fromkeys(k[0] for k in pinocchio))
    for build in builds:
        if len(builds) > 1:
            print(f"\nBuild {build}:\n")
        print("| model | dof | operation | Pinocchio | torqued, one | ratio | torqued, batch 4096 | ratio |")
        print("|---|---|---|---|---|---|---|---|")
        for name in names:
            rounds = sorted(r for (n, r) in pinocchio if n == name)
            for op, field, label in OPS:
                pin = [pinocchio[(name, r)][field] for r in rounds]
                cells = [f"{statistics.median(pin):.0f}"]
                for batch in (1, 4096):
                    ours = [torqued.get((build, name, r, op, batch)) for r in rounds]
                    ratios = [o / p for o, p in zip(ours, pin) if o is not None]
                    if not ratios:
                        cells += ["-", "-"]
                        continue
                    ns = statistics.median(o for o in ours if o is not None)
                    cells += [f"{ns:.1f}" if ns < 100 else f"{ns:.0f}", f"{statistics.median(ratios):.3f}"]
                print(f"| {name} | {dofs[name]} | {label} | " + " | ".join(cells) + " |")
    for build in builds[1:]:
        print(f"\n{build} against {builds[0]} (time ratio, median of rounds; < 1 is faster):\n")
        print("| model | operation | one | batch 4096 |")
        print("|---|---|---|---|")
        for name in names:
            rounds = sorted(r for (n, r) in pinocchio if n == name)
            for op, _, label in OPS:
                cells = []
                for batch in (1, 4096):
                    pairs = [(torqued.get((build, name, r, op, batch)), torqued.get((builds[0], name, r, op, batch))) for r in rounds]
                    ratios = [a / b for a, b in pairs if a is not None and b is not None]
                    cells.append(f"{statistics.median(ratios):.3f}" if ratios else "-")
                print(f"| {name} | {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
