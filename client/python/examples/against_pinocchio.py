"""The batch of numpy_batch.py, computed by torqued and by Pinocchio's ``rnea`` in process,
and the two compared value by value. Without Pinocchio (``pip install pin``) it says so and
exits 0.

    torqued &                                    # a server with the built-in models
    python3 client/python/examples/against_pinocchio.py --instance torqued

The Panda comes from Pinocchio's example-robot-data when it is installed (its finger joints
locked at 0, as torqued's built-in ``panda`` has them), else from the repository's URDF.
"""

import argparse
import pathlib
import sys

import numpy as np
import torqued

REPO = pathlib.Path(__file__).resolve().parents[3]
TOLERANCE = 1e-9  # relative: max |Δτ| / max |τ|


def pinocchio_panda(pin):
    """Pinocchio's Panda arm: example-robot-data's with the fingers locked, or our URDF."""
    try:
        import example_robot_data
    except ImportError:
        urdf = REPO / "server" / "dynamics" / "models" / "panda_arm.urdf"
        return pin.buildModelFromUrdf(str(urdf)), f"{urdf.relative_to(REPO)}"
    full = example_robot_data.load("panda").model
    fingers = [full.getJointId(name) for name in full.names if "finger" in name]
    return pin.buildReducedModel(full, fingers, pin.neutral(full)), "example-robot-data"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default=None, help="the server's instance (default $TORQUED_INSTANCE, else torqued)")
    parser.add_argument("--count", type=int, default=4096, help="configurations compared")
    args = parser.parse_args()

    try:
        import pinocchio as pin
    except ImportError:
        print("Pinocchio is not installed (pip install pin): nothing to compare against")
        return 0

    client = torqued.Client(instance=args.instance)
    model = client.model("panda")
    count = min(args.count, client.max_batch)
    pmodel, source = pinocchio_panda(pin)
    pmodel.gravity.linear = np.array(model.gravity_vector)
    pdata = pmodel.createData()
    # Pinocchio's joints, the universe first; the same names in the same order as torqued's.
    if list(pmodel.names)[1:] != model.joint_names:
        print(f"Pinocchio's joints {list(pmodel.names)[1:]} are not torqued's {model.joint_names}")
        return 1

    # The same batch as numpy_batch.py.
    rng = np.random.default_rng(0)
    low = np.array([lo if lo is not None else -np.pi for lo, _ in model.limits])
    high = np.array([hi if hi is not None else np.pi for _, hi in model.limits])
    Q = rng.uniform(low, high, (count, model.dof))
    QD = rng.uniform(-1, 1, (count, model.dof))
    QDD = rng.uniform(-1, 1, (count, model.dof))

    batch = model.batch("rnea", count)
    batch.q[:], batch.qd[:], batch.qdd[:] = Q, QD, QDD
    tau = batch.send().tau
    want = np.array([pin.rnea(pmodel, pdata, Q[k], QD[k], QDD[k]) for k in range(count)])

    error = np.max(np.abs(tau - want)) / np.max(np.abs(want))
    print(f"{count} configurations, Pinocchio {pin.__version__} with the Panda of {source}")
    print(f"max |tau_torqued - tau_pinocchio| = {np.max(np.abs(tau - want)):.3e} N·m, relative {error:.3e}")
    if error > TOLERANCE:
        print(f"more than the tolerance {TOLERANCE:g}")
        return 1
    print("the same values")
    return 0


if __name__ == "__main__":
    sys.exit(main())
