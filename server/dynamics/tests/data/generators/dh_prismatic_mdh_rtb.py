#!/usr/bin/env python3
"""Reference data for a modified-DH arm with prismatic rows, computed by roboticstoolbox-python
(never by torqued).

    python3 -m venv /tmp/peers && /tmp/peers/bin/pip install roboticstoolbox-python==1.5.0
    /tmp/peers/bin/python generators/dh_prismatic_mdh_rtb.py   # from server/tests/data

An RPRP arm in Craig's (modified) convention whose prismatic rows carry a fixed angle `theta`
and a non-zero `offset` (d = q + offset), and whose revolute rows carry offsets too
(θ = q + offset) — the semantics torqued must share with the toolbox. Writes
dh_prismatic_mdh.json: the table (`links`, readable by torqued as a DH model file) and 50
samples of `q`, `v`, `a`, `tau_rigid`, `g`, `M` (row-major) and `qdd`.
"""
import json
import os

import numpy as np
import roboticstoolbox as rtb

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)

rows = [
    dict(type="R", a=0.0, alpha=0.0, d=0.35, offset=0.3, m=3.2, r=[0.02, 0.01, -0.05],
         I=[[0.04, 0.001, 0.0], [0.001, 0.035, -0.002], [0.0, -0.002, 0.02]], qlim=[-2.5, 2.5]),
    dict(type="P", a=0.1, alpha=-np.pi / 2, theta=np.pi / 2, offset=0.2, m=2.1,
         r=[0.0, 0.03, -0.12], I=[[0.02, 0.0, 0.0], [0.0, 0.022, 0.001], [0.0, 0.001, 0.006]],
         qlim=[0.0, 0.4]),
    dict(type="R", a=0.05, alpha=np.pi / 2, d=0.12, offset=-0.4, m=1.4, r=[0.04, 0.0, 0.02],
         I=[[0.006, 0.0, 0.0005], [0.0, 0.007, 0.0], [0.0005, 0.0, 0.004]], qlim=[-2.0, 2.0]),
    dict(type="P", a=0.02, alpha=0.3, theta=-0.7, offset=0.05, m=0.8, r=[0.01, -0.01, 0.03],
         I=[[0.002, 0.0, 0.0], [0.0, 0.0025, 0.0], [0.0, 0.0, 0.0015]], qlim=[-0.1, 0.1]),
]

links = []
for row in rows:
    common = dict(a=row["a"], alpha=row["alpha"], offset=row["offset"], m=row["m"], r=row["r"],
                  I=np.array(row["I"]), qlim=row["qlim"], Jm=0.0, B=0.0, Tc=[0.0, 0.0], G=1.0)
    if row["type"] == "R":
        links.append(rtb.RevoluteMDH(d=row["d"], **common))
    else:
        links.append(rtb.PrismaticMDH(theta=row["theta"], **common))
robot = rtb.DHRobot(links, name="prismatic_mdh", gravity=[0.0, 0.0, -9.81])

rng = np.random.default_rng(20261216)
samples = {k: [] for k in ["q", "v", "a", "tau_rigid", "g", "M", "qdd"]}
for _ in range(50):
    q = np.array([rng.uniform(*row["qlim"]) for row in rows])
    v = rng.uniform(-2.0, 2.0, len(rows))
    a = rng.uniform(-5.0, 5.0, len(rows))
    tau = robot.rne(q, v, a, gravity=[0.0, 0.0, -9.81])
    g = robot.gravload(q, gravity=[0.0, 0.0, -9.81])
    M = robot.inertia(q)
    qdd = robot.accel(q, v, tau, gravity=[0.0, 0.0, -9.81])
    for key, value in [("q", q), ("v", v), ("a", a), ("tau_rigid", tau), ("g", g),
                       ("M", np.asarray(M).reshape(-1)), ("qdd", qdd)]:
        samples[key].append([float(x) for x in np.asarray(value).reshape(-1)])

table_rows = []
for row in rows:
    out = {"type": row["type"], "a": row["a"], "alpha": row["alpha"], "offset": row["offset"],
           "m": row["m"], "r": row["r"], "I_com": row["I"], "qlim": row["qlim"]}
    if row["type"] == "R":
        out["d"] = row["d"]
    else:
        out["theta"] = row["theta"]
    table_rows.append(out)

doc = {
    "model": "prismatic_mdh",
    "generator": f"roboticstoolbox-python {rtb.__version__}, generators/dh_prismatic_mdh_rtb.py",
    "convention": "modified (Craig): T = Rx(alpha) Tx(a) Rz(theta) Tz(d); R rows theta = q + offset; P rows d = q + offset, theta fixed",
    "mdh": True,
    "n": len(rows),
    "gravity_world": [0.0, 0.0, -9.81],
    "links": table_rows,
    "samples": samples,
}
with open(os.path.join(DATA, "dh_prismatic_mdh.json"), "w") as f:
    json.dump(doc, f)
print("tau[0]", samples["tau_rigid"][0])
