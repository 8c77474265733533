#!/usr/bin/env python3
"""Reference data for humanoid_unsorted.urdf, computed by Pinocchio (never by torqued).

    python3 -m venv /tmp/peers && /tmp/peers/bin/pip install pin==4.1.0
    /tmp/peers/bin/python generators/humanoid_pinocchio.py   # from server/tests/data

Writes humanoid_unsorted.json in the layout of the other reference files: `joint_names` in
Pinocchio's dof order, and 50 samples of q (one angle or position per dof, `q_angle`), q̇ (`v`),
q̈ (`a`), τ (`tau`, rigid bodies), g (`g`), C(q, q̇)q̇ + g (`nle`), M (`M`, row-major) and
forward dynamics (`qdd`). Gravity [0, 0, -9.81] m/s².
"""
import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)
URDF = os.path.join(DATA, "humanoid_unsorted.urdf")

model = pin.buildModelFromUrdf(URDF)
model.gravity.linear = np.array([0.0, 0.0, -9.81])
data = model.createData()
rng = np.random.default_rng(20261215)

names = [model.names[j] for j in range(1, model.njoints)]


def pinocchio_q(angles):
    """One angle/position per dof -> Pinocchio's q (continuous joints as cos, sin)."""
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        x = angles[joint.idx_v]
        if joint.nq == 2:
            q[joint.idx_q : joint.idx_q + 2] = [np.cos(x), np.sin(x)]
        else:
            q[joint.idx_q] = x
    return q


samples = {k: [] for k in ["q_angle", "v", "a", "tau", "g", "nle", "M", "qdd"]}
for _ in range(50):
    angles = np.zeros(model.nv)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        lo = model.lowerPositionLimit[joint.idx_q]
        hi = model.upperPositionLimit[joint.idx_q]
        if joint.nq == 2 or not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
            lo, hi = -np.pi, np.pi
        angles[joint.idx_v] = rng.uniform(lo, hi)
    q = pinocchio_q(angles)
    v = rng.uniform(-2.0, 2.0, model.nv)
    a = rng.uniform(-5.0, 5.0, model.nv)
    tau = pin.rnea(model, data, q, v, a).copy()
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    qdd = pin.aba(model, data, q, v, tau).copy()
    for key, value in [("q_angle", angles), ("v", v), ("a", a), ("tau", tau), ("g", g),
                       ("nle", nle), ("M", M.reshape(-1)), ("qdd", qdd)]:
        samples[key].append([float(x) for x in value])

out = {
    "model": "humanoid_unsorted",
    "generator": f"Pinocchio {pin.__version__}, generators/humanoid_pinocchio.py",
    "joint_names": names,
    # depth-first with siblings in the order the file declares them (for the file-order test)
    "file_order": [
        "torso_yaw", "neck_yaw", "Chest_slide", "arm2_shoulder", "arm2_elbow", "arm10_shoulder",
        "arm10_elbow", "Wrist", "right_hip_pitch", "right_knee", "right_ankle",
        "left_hip_pitch", "left_knee", "left_ankle",
    ],
    "gravity": [0.0, 0.0, -9.81],
    "samples": samples,
}
with open(os.path.join(DATA, "humanoid_unsorted.json"), "w") as f:
    json.dump(out, f)
print("dof order:", names)
