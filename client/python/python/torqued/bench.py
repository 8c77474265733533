"""Side by side, one run, one machine: torqued from Python (single configurations and a batch
through the server) against torquectl's own round trip and Pinocchio's Python API in process.

    python -m torqued.bench [--instance I] [--model panda] [--urdf PATH] [--n 20000]
                            [--batch 4096] [--torquectl PATH]

Needs a running server (``torqued``). Pinocchio (``pip install pin``) is timed on ``--urdf``
(the repository's Panda URDF by default) and skipped, with a note, when it is not installed;
torquectl is timed when it is on PATH or given with ``--torquectl``.
"""

import argparse
import json
import pathlib
import shutil
import statistics
import subprocess
import time

import numpy as np

import torqued

REPO = pathlib.Path(__file__).resolve().parents[4]


def percentile(samples, p):
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, round((len(ordered) - 1) * p))]


def single_round_trips(call, n):
    times = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        call()
        times.append((time.perf_counter_ns() - t0) / 1000.0)
    return times


def batch_rate(call, count, seconds=1.0):
    call()
    rounds, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        call()
        rounds += 1
    return rounds * count / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(prog="python -m torqued.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default=None, help="the server's --instance (default $TORQUED_INSTANCE or torqued)")
    parser.add_argument("--model", default="panda", help="served model to time")
    parser.add_argument("--urdf", default=str(REPO / "server/dynamics/models/panda_arm.urdf"), help="the same model's URDF, for Pinocchio")
    parser.add_argument("--n", type=int, default=20000, help="single-configuration calls timed")
    parser.add_argument("--batch", type=int, default=4096, help="configurations per batch")
    parser.add_argument("--torquectl", default=shutil.which("torquectl"), help="torquectl binary for its same-run round trip")
    args = parser.parse_args()

    client = torqued.Client(instance=args.instance)
    model = client.model(args.model)
    rng = np.random.default_rng(1)
    dof = model.dof
    q, qd, qdd = (rng.uniform(-1, 1, dof) for _ in range(3))
    Q, QD, QDD = (rng.uniform(-1, 1, (args.batch, dof)) for _ in range(3))
    rows = []

    for _ in range(1000):
        model.rnea(q, qd, qdd)
    single = single_round_trips(lambda: model.rnea(q, qd, qdd), args.n)
    rows.append(("torqued from Python, single rnea", statistics.median(single), percentile(single, 0.99), 1e6 / statistics.median(single)))
    rate = batch_rate(lambda: model.rnea(Q, QD, QDD), args.batch)
    rows.append((f"torqued from Python, batch of {args.batch}", None, None, rate))

    def zero_copy():
        batch = model.batch("rnea", args.batch)
        batch.q[:], batch.qd[:], batch.qdd[:] = Q, QD, QDD
        return batch.send().tau

    rows.append((f"torqued zero-copy batch of {args.batch}", None, None, batch_rate(zero_copy, args.batch)))

    notes = []
    if args.torquectl:
        instance = client.instance
        latency = json.loads(subprocess.run([args.torquectl, "--instance", instance, "bench", "latency", "--model", args.model, "--n", str(args.n), "--no-uds", "--json"], check=True, capture_output=True, text=True).stdout)
        rows.append(("torquectl bench latency (Rust), single", latency["torqued"]["p50_us"], latency["torqued"]["p99_us"], 1e6 / latency["torqued"]["p50_us"]))
        throughput = json.loads(subprocess.run([args.torquectl, "--instance", instance, "bench", "throughput", "--model", args.model, "--batch", str(args.batch), "--seconds", "1", "--json"], check=True, capture_output=True, text=True).stdout)
        rows.append((f"torquectl bench throughput (Rust), batch of {args.batch}", None, None, throughput["configs_per_s"]))
    else:
        notes.append("torquectl not found (pass --torquectl): no Rust round trip to compare with")

    pin = None
    try:
        import pinocchio as pin
    except ImportError:
        notes.append("Pinocchio not installed (pip install pin): skipped")
    else:
        if not pathlib.Path(args.urdf).exists():
            notes.append(f"{args.urdf} not found (pass --urdf): Pinocchio skipped")
            pin = None
    if pin is not None:
        pmodel = pin.buildModelFromUrdf(args.urdf)
        pdata = pmodel.createData()
        if pmodel.nv != dof:
            notes.append(f"{args.urdf} has {pmodel.nv} dof, the served model {dof}: Pinocchio skipped")
        else:
            for _ in range(1000):
                pin.rnea(pmodel, pdata, q, qd, qdd)
            times = single_round_trips(lambda: pin.rnea(pmodel, pdata, q, qd, qdd), args.n)
            rows.append(("Pinocchio pin.rnea in process, single", statistics.median(times), percentile(times, 0.99), 1e6 / statistics.median(times)))

            def loop():
                for k in range(args.batch):
                    pin.rnea(pmodel, pdata, Q[k], QD[k], QDD[k])

            rows.append((f"Pinocchio Python loop over {args.batch}", None, None, batch_rate(loop, args.batch)))

    print(f"{'':<48} {'p50 µs':>9} {'p99 µs':>9} {'configs/s':>12}")
    for name, p50, p99, per_s in rows:
        cell = lambda v: f"{v:9.2f}" if v is not None else f"{'':>9}"
        print(f"{name:<48} {cell(p50)} {cell(p99)} {per_s:12.4g}")
    for note in notes:
        print(f"note: {note}")


if __name__ == "__main__":
    main()
