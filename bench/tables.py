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
    ("jacobian", "jacobian_ns", "one frame Jacobian (Pinocchio: computeJointJacobians + getFrameJacobian)"),
    ("frames", "placements_ns", "placements of the links (Pinocchio: forwardKinematics + updateFramePlacements)"),
]


def main(path):
    lines = [json.loads(l) for l in open(path) if l.strip()]
    header = lines[0]
    pinocchio = defaultdict(dict)  # (name, round) -> line
    torqued = {}  # (build, name, round, op, batch) -> ns
    dofs = {}
    server = [l for l in lines[1:] if "latency" in l or "throughput" in l]
    lines = [lines[0]] + [l for l in lines[1:] if "latency" not in l and "throughput" not in l]
    for line in lines[1:]:
        key = (line["name"], line["round"])
        if "pinocchio" in line:
            pinocchio[key] = line["pinocchio"]
            dofs[line["name"]] = line["pinocchio"]["dof"]
        else:
            t = line["torqued"]
            torqued[(line.get("build", ""),) + key + (t["op"], t["batch"])] = t["ns_per_config"]
    print(f"{header['date']}, commit {header['commit']}, {header['machine']} "
          f"({header['cores']} cores, widest vector unit {header['widest']}).\n")
    if server:
        server_tables(server)
    if torqued:
        print("Operations: ns per configuration, medians over rounds; ratio = torqued / "
              "Pinocchio, the median of the rounds' own ratios.")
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
                pin = [pinocchio[(name, r)].get(field, 0) for r in rounds]
                if not all(pin):
                    continue  # not measured for this model (kinematics: links given only)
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


def server_tables(lines):
    """The lines of bench/server.sh: round trips against echo, and throughput."""
    med = statistics.median
    print("Round trip, Panda RNEA, one configuration per request (µs; medians over rounds):\n")
    print("| server | torqued p50 | p99 | p99.9 | echo p50 | torqued p50 / echo p50 | in process p50 |")
    print("|---|---|---|---|---|---|---|")
    for mode in ("spin", "wait"):
        rows = [l["latency"] for l in lines if "latency" in l and l["mode"] == mode]
        if not rows:
            continue
        t = lambda k, part="torqued": med(r[part][k] for r in rows)
        ratio = med(r["torqued"]["p50_us"] / r["echo"]["p50_us"] for r in rows)
        print(f"| {mode} | {t('p50_us'):.2f} | {t('p99_us'):.2f} | {t('p999_us'):.1f} | "
              f"{t('p50_us', 'echo'):.2f} | {ratio:.2f} | {t('p50_us', 'in_process'):.2f} |")
    print("\nThroughput, Panda RNEA, batches of 4096, two in flight, server --workers 2 "
          "(M configurations/s; medians over rounds):\n")
    print("| server | torqued | in process, same workers | torqued / in process |")
    print("|---|---|---|---|")
    for mode in ("spin", "wait"):
        rows = [l["throughput"] for l in lines if "throughput" in l and l["mode"] == mode]
        if not rows:
            continue
        print(f"| {mode} | {med(r['configs_per_s'] for r in rows) / 1e6:.2f} | "
              f"{med(r['in_process_configs_per_s'] for r in rows) / 1e6:.2f} | "
              f"{med(r['fraction_of_in_process'] for r in rows):.2f} |")
    print()


if __name__ == "__main__":
    main(sys.argv[1])
