"""A numpy batch through a torqued server: 4096 configurations of inverse dynamics written
straight into the request's shared memory, and τ read as a view onto the answer.

    torqued &                                    # a server with the built-in models
    python3 client/python/examples/numpy_batch.py --instance torqued

Prints the result's shape and the throughput in configurations per second.
"""

import argparse
import time

import numpy as np
import torqued


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default=None, help="the server's instance (default $TORQUED_INSTANCE, else torqued)")
    parser.add_argument("--model", default="panda", help="a served model")
    parser.add_argument("--count", type=int, default=4096, help="configurations per batch")
    parser.add_argument("--batches", type=int, default=20, help="batches timed")
    args = parser.parse_args()

    client = torqued.Client(instance=args.instance)
    model = client.model(args.model)
    count = min(args.count, client.max_batch)

    # Random configurations: q within the joint limits (rad, m), q̇ in rad/s, q̈ in rad/s².
    rng = np.random.default_rng(0)
    low = np.array([lo if lo is not None else -np.pi for lo, _ in model.limits])
    high = np.array([hi if hi is not None else np.pi for _, hi in model.limits])
    Q = rng.uniform(low, high, (count, model.dof))
    QD = rng.uniform(-1, 1, (count, model.dof))
    QDD = rng.uniform(-1, 1, (count, model.dof))

    start = time.perf_counter()
    for _ in range(args.batches):
        batch = model.batch("rnea", count)  # views of shape (count, dof) onto shared memory
        batch.q[:], batch.qd[:], batch.qdd[:] = Q, QD, QDD
        tau = batch.send().tau  # read-only (count, dof) view onto the answer, N·m
    elapsed = time.perf_counter() - start

    print(f"{args.batches} batches of {count} {model.name} configurations")
    print(f"tau shape {tau.shape}, dtype {tau.dtype}; tau[0] = {np.array2string(tau[0], precision=4)} N·m")
    print(f"throughput {count * args.batches / elapsed:.0f} configurations/s")


if __name__ == "__main__":
    main()
