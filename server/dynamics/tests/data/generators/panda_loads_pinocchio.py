#!/usr/bin/env python3
"""Reference data for external wrenches and a payload on the Panda, computed by Pinocchio
(never by torqued).

    python3 -m venv /tmp/peers && /tmp/peers/bin/pip install pin==4.1.0
    /tmp/peers/bin/python generators/panda_loads_pinocchio.py   # from server/dynamics/tests/data

Writes panda_loads.json (50 samples under `samples`) for server/dynamics/models/panda_arm.urdf (gravity [0, 0, -9.81] m/s²):
- `wrench_links`: the links external wrenches act on (one on a moving link's own frame, one on
  a link welded to the last moving link by fixed joints); per sample, `wrenches` holds
  [fx, fy, fz, mx, my, mz] for each link in turn: the wrench the environment applies to the link, in the
  link's frame, moment about the link's origin (N, N·m).
- `tau_wrench` = rnea(q, v, a, fext), `nle_wrench` = rnea(q, v, 0, fext),
  `qdd_wrench` = aba(q, v, tau, fext) with `tau` drawn at random.
- `payload`: a body fixed to `payload.link` (mass kg, centre of mass m in the link frame,
  inertia about the centre of mass kg·m² in the link's axes, row-major 3 × 3), and with it
  `tau_payload`, `M_payload` (row-major) and `qdd_payload` (aba(q, v, tau)).
"""
import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)
URDF = os.path.join(DATA, "..", "..", "models", "panda_arm.urdf")

model = pin.buildModelFromUrdf(URDF)
model.gravity.linear = np.array([0.0, 0.0, -9.81])
data = model.createData()
rng = np.random.default_rng(20261216)

WRENCH_LINKS = ["panda_link5", "panda_hand"]
PAYLOAD = {
    "link": "panda_hand",
    "mass": 1.3,
    "com": [0.01, -0.02, 0.08],
    "inertia": [[0.004, 0.0002, -0.0003], [0.0002, 0.005, 0.0001], [-0.0003, 0.0001, 0.003]],
}


def frame(link):
    frame_id = model.getFrameId(link)
    return model.frames[frame_id]


def joint_wrenches(wrenches):
    """Link-frame wrenches -> Pinocchio's fext: one Force per joint, in the joint's frame."""
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for link, w in zip(WRENCH_LINKS, wrenches):
        f = frame(link)
        force = pin.Force(np.array(w[:3]), np.array(w[3:]))
        fext[f.parentJoint] = fext[f.parentJoint] + f.placement.act(force)
    return fext


payload_model = model.copy()
f = frame(PAYLOAD["link"])
inertia = pin.Inertia(
    PAYLOAD["mass"], np.array(PAYLOAD["com"]), np.array(PAYLOAD["inertia"])
)
payload_model.appendBodyToJoint(f.parentJoint, inertia, f.placement)
payload_data = payload_model.createData()

keys = ["q", "v", "a", "tau", "wrenches", "tau_wrench", "nle_wrench", "qdd_wrench",
        "tau_payload", "M_payload", "qdd_payload"]
samples = {k: [] for k in keys}
for _ in range(50):
    q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
    v = rng.uniform(-2.0, 2.0, model.nv)
    a = rng.uniform(-5.0, 5.0, model.nv)
    tau = rng.uniform(-20.0, 20.0, model.nv)
    wrenches = [list(rng.uniform(-30.0, 30.0, 3)) + list(rng.uniform(-3.0, 3.0, 3))
                for _ in WRENCH_LINKS]
    fext = joint_wrenches(wrenches)
    M = pin.crba(payload_model, payload_data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    row = {
        "q": q, "v": v, "a": a, "tau": tau, "wrenches": [x for w in wrenches for x in w],
        "tau_wrench": pin.rnea(model, data, q, v, a, fext).copy(),
        "nle_wrench": pin.rnea(model, data, q, v, np.zeros(model.nv), fext).copy(),
        "qdd_wrench": pin.aba(model, data, q, v, tau, fext).copy(),
        "tau_payload": pin.rnea(payload_model, payload_data, q, v, a).copy(),
        "M_payload": M.reshape(-1),
        "qdd_payload": pin.aba(payload_model, payload_data, q, v, tau).copy(),
    }
    for k in keys:
        value = row[k]
        samples[k].append(value if isinstance(value, list) else [float(x) for x in value])

out = {
    "source": f"pinocchio {pin.__version__}",
    "urdf": "server/dynamics/models/panda_arm.urdf",
    "gravity": [0.0, 0.0, -9.81],
    "joint_names": [model.names[j] for j in range(1, model.njoints)],
    "wrench_links": WRENCH_LINKS,
    "payload": PAYLOAD,
    "samples": samples,
}
with open(os.path.join(DATA, "panda_loads.json"), "w") as fh:
    json.dump(out, fh, indent=1)
print("wrote panda_loads.json")
