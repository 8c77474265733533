#!/usr/bin/env python3
"""Floating-base dynamics and kinematics reference data, computed by Pinocchio (never by torqued).

Setup (once; example-robot-data is needed only for the talos preset):

    python3 -m venv /tmp/pinvenv
    /tmp/pinvenv/bin/pip install pin==4.1.0 example-robot-data==6.0.0

Usage (from server/dynamics; paths default to this repository's tests/data and models):

    # talos (default preset) -> tests/data/talos_floating.json
    /tmp/pinvenv/bin/python tests/data/generators/floating_kinematics_pinocchio.py
    # humanoid / humanoid-fixed -> tests/data/humanoid_unsorted_{floating,kinematics}.json
    /tmp/pinvenv/bin/python tests/data/generators/floating_kinematics_pinocchio.py --preset humanoid
    /tmp/pinvenv/bin/python tests/data/generators/floating_kinematics_pinocchio.py \\
        --preset humanoid-fixed
    # solo12 free-flyer: reproduces solo12_floating.json's samples bit for bit (seed 5, 20 samples)
    /tmp/pinvenv/bin/python tests/data/generators/floating_kinematics_pinocchio.py \\
        --preset solo12 --out /tmp/solo12_floating.json
    # any URDF
    /tmp/pinvenv/bin/python tests/data/generators/floating_kinematics_pinocchio.py \\
        --urdf FILE --name NAME --out OUT.json [--fixed] [--links a,b,c] [--n N] [--seed S]

--urdf, --name, --out, --seed, --n and --links override a preset's values; --fixed makes any run
fixed-base (humanoid-fixed is always fixed-base).

Presets (seeds are fixed, so every run writes the same file):
- talos:  example-robot-data's talos_data/robots/talos_full_v2.urdf, read from the installed
          package (found with importlib.metadata under cmeel.prefix/share/example-robot-data/
          robots/), with a free-flyer, seed 20261221, 8 samples, links left_sole_link,
          right_sole_link, gripper_left_base_link, imu_link (fixed to torso_2_link), base_link.
          Although example-robot-data is BSD-3-Clause, this file's own header puts it under CC
          BY-NC-ND 3.0 (Copyright PAL Robotics), which forbids sharing derivatives, so no copy of
          it, whole or stripped, is kept in this repository: it is read from the package, and the
          output's "source" names the package, its version, the file and its sha256.
- humanoid: tests/data/humanoid_unsorted.urdf (written for these tests) with a free-flyer, seed
          20261222, 10 samples, links right_foot (leaf of the right leg), Wrist_plate (leaf of
          arm10), head_mount (fixed to torso by neck_mount), pelvis (the root)
          -> tests/data/humanoid_unsorted_floating.json.
- humanoid-fixed: the same URDF with a fixed base, seed 20261222, 10 samples, links right_foot,
          Wrist_plate, head_mount -> tests/data/humanoid_unsorted_kinematics.json.
- solo12: models/solo12_fixed.urdf with a free-flyer, seed 5, 20 samples, links FL_FOOT, HR_FOOT,
          base_link: the sampling of gen_floating_kin.py, which wrote solo12_floating.json; only
          "generator", "source" and "conventions" differ from that file. Writes
          /tmp/solo12_floating.json unless --out is given.

Output: one JSON object with model, generator, source, floating, nq, nv, joints (name, type, nq, nv
in Pinocchio's order), joint_names, links, gravity, conventions (the text below) and samples (q,
q_angle, v, a, tau, gravity, nle, M, qdd, com, Jcom: one list per sample; frames: per sample, per
link, R, p, J_world, J_local, J_local_world_aligned). "source" identifies the URDF read: for the
talos preset {package, version, path (inside the package's robots/ folder), sha256}, otherwise
{path (relative to the repository root when the file lies in it), sha256}; sha256 is of the
file's bytes.

Sampling: base position uniform(-1, 1)^3, base quaternion a normalised 4-d standard normal (a
uniform random unit quaternion); revolute/prismatic joints uniform within their limits where both
are finite, else uniform(-pi, pi); continuous joints an angle uniform(-pi, pi); v uniform(-2, 2),
a uniform(-5, 5). tau = rnea(q, v, a); qdd = aba(q, v, tau).

Conventions:
Pinocchio's conventions throughout (Pinocchio 4.1):
- floating: pin.buildModelFromUrdf(URDF, pin.JointModelFreeFlyer()) (joint "root_joint");
  q = [x y z qx qy qz qw | joints] (nq = nv + 1), v and a = [linear, angular velocity/acceleration
  of the base, both in the base frame | joints]; tau[0:6] = base wrench (force, moment) in the base
  frame. Joint order: Pinocchio's (depth-first, siblings by name).
- mimic joints: no mimic flag is passed, so every URDF <mimic> joint is an independent dof.
- fixed joints are not dofs: their child links are BODY frames on the moving joint above them
  (placement = the composed fixed-joint origins); their inertias are merged into that body.
- continuous joints: the angle is given (q_angle); Pinocchio's (cos, sin) pair is internal.
  q_angle = q with each continuous joint's (cos, sin) replaced by its angle (base: the 7 values of q).
- gravity = model.gravity (world frame). M is symmetric, row-major nv x nv; nle = C(q, v) v + g.
- kinematics: for each listed link (a BODY frame), its placement in the world (R row-major 3x3, p)
  and its frame Jacobian (6 x nv row-major, rows: linear then angular) in WORLD, LOCAL and
  LOCAL_WORLD_ALIGNED; the centre of mass (world) and its Jacobian (3 x nv row-major).
"""
import argparse
import hashlib
import json
import math
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)  # server/dynamics/tests/data
MODELS = os.path.join(os.path.dirname(os.path.dirname(DATA)), "models")  # server/dynamics/models
REPO = os.path.dirname(os.path.dirname(os.path.dirname(MODELS)))  # repository root

TALOS_PKG = "example-robot-data"
TALOS_SRC = "talos_data/robots/talos_full_v2.urdf"  # CC BY-NC-ND 3.0: read in place, never copied
HUMANOID = os.path.join(DATA, "humanoid_unsorted.urdf")

PRESETS = {
    "talos": dict(urdf=None, package=(TALOS_PKG, TALOS_SRC), name="talos_floating",
                  out=os.path.join(DATA, "talos_floating.json"), seed=20261221, n=8,
                  links="left_sole_link,right_sole_link,gripper_left_base_link,imu_link,base_link"),
    "humanoid": dict(urdf=HUMANOID, name="humanoid_unsorted_floating",
                     out=os.path.join(DATA, "humanoid_unsorted_floating.json"), seed=20261222,
                     n=10, links="right_foot,Wrist_plate,head_mount,pelvis"),
    "humanoid-fixed": dict(urdf=HUMANOID, name="humanoid_unsorted_kinematics", fixed=True,
                           out=os.path.join(DATA, "humanoid_unsorted_kinematics.json"),
                           seed=20261222, n=10, links="right_foot,Wrist_plate,head_mount"),
    "solo12": dict(urdf=os.path.join(MODELS, "solo12_fixed.urdf"), name="solo12_floating",
                   out="/tmp/solo12_floating.json", seed=5, n=20,
                   links="FL_FOOT,HR_FOOT,base_link"),
}


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def package_urdf(package, path):
    """The installed package's file robots/PATH (example-robot-data 6 ships data only, under
    cmeel.prefix) and the output's "source" for it."""
    from importlib.metadata import distribution

    dist = distribution(package)
    urdf = str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/" + path))
    assert os.path.isfile(urdf), urdf
    return urdf, dict(package=package, version=dist.version, path=path, sha256=sha256(urdf))


def file_source(urdf):
    full = os.path.abspath(urdf)
    rel = os.path.relpath(full, REPO)
    path = full if rel.startswith(os.pardir) else rel.replace(os.sep, "/")
    return dict(path=path, sha256=sha256(urdf))


def conventions():
    return __doc__.split("Conventions:\n", 1)[1].strip()


def generate(urdf, name, out, fixed=False, seed=11, n=20, links="", source=None):
    model = (pin.buildModelFromUrdf(urdf) if fixed
             else pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()))
    data = model.createData()
    rng = np.random.default_rng(seed)
    links = [l for l in links.split(",") if l] or [
        model.frames[i].name for i in range(len(model.frames))
        if model.frames[i].type == pin.FrameType.BODY][-3:]
    fids = [model.getFrameId(l, pin.FrameType.BODY) for l in links]
    assert all(f < len(model.frames) for f in fids), links
    joints = []
    for i in range(1, model.njoints):
        j = model.joints[i]
        joints.append(dict(name=model.names[i], type=j.shortname(), nq=j.nq, nv=j.nv))
    S = {k: [] for k in ["q", "q_angle", "v", "a", "tau", "gravity", "nle", "M", "qdd", "com",
                         "Jcom", "frames"]}
    for _ in range(n):
        q = np.zeros(model.nq)
        qa = []
        for i in range(1, model.njoints):
            j = model.joints[i]
            iq = j.idx_q
            if j.shortname() == "JointModelFreeFlyer":
                p = rng.uniform(-1, 1, 3)
                quat = rng.normal(size=4)
                quat /= np.linalg.norm(quat)
                q[iq:iq + 7] = np.r_[p, quat]
                qa += list(q[iq:iq + 7])
            elif j.nq == 2:
                th = rng.uniform(-math.pi, math.pi)
                q[iq:iq + 2] = [math.cos(th), math.sin(th)]
                qa.append(th)
            else:
                assert j.nq == 1, j.shortname()
                lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
                x = (rng.uniform(lo, hi) if np.isfinite(lo) and np.isfinite(hi) and hi > lo
                     else rng.uniform(-math.pi, math.pi))
                q[iq] = x
                qa.append(x)
        v = rng.uniform(-2, 2, model.nv)
        acc = rng.uniform(-5, 5, model.nv)
        tau = pin.rnea(model, data, q, v, acc).copy()
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        S["q"].append(q.tolist())
        S["q_angle"].append([float(x) for x in qa])
        S["v"].append(v.tolist())
        S["a"].append(acc.tolist())
        S["tau"].append(tau.tolist())
        S["M"].append(M.ravel().tolist())
        S["gravity"].append(pin.computeGeneralizedGravity(model, data, q).tolist())
        S["nle"].append(pin.nonLinearEffects(model, data, q, v).tolist())
        S["qdd"].append(pin.aba(model, data, q, v, tau).tolist())
        S["com"].append(pin.centerOfMass(model, data, q).tolist())
        S["Jcom"].append(pin.jacobianCenterOfMass(model, data, q).ravel().tolist())
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        fr = {}
        for l, f in zip(links, fids):
            X = data.oMf[f]
            J = {rf: pin.getFrameJacobian(model, data, f, getattr(pin.ReferenceFrame, rf))
                 for rf in ("WORLD", "LOCAL", "LOCAL_WORLD_ALIGNED")}
            fr[l] = dict(R=X.rotation.ravel().tolist(), p=X.translation.tolist(),
                         J_world=J["WORLD"].ravel().tolist(), J_local=J["LOCAL"].ravel().tolist(),
                         J_local_world_aligned=J["LOCAL_WORLD_ALIGNED"].ravel().tolist())
        S["frames"].append(fr)
    out_d = dict(model=name,
                 generator="pinocchio %s (floating_kinematics_pinocchio.py)" % pin.__version__,
                 source=source or file_source(urdf), floating=not fixed, nq=model.nq, nv=model.nv, joints=joints,
                 joint_names=[j["name"] for j in joints], links=links,
                 gravity=list(model.gravity.linear), conventions=conventions(), samples=S)
    with open(out, "w") as f:
        json.dump(out_d, f)
    print(name, "nq", model.nq, "nv", model.nv, "mass", pin.computeTotalMass(model),
          "links", links, "->", out, os.path.getsize(out), "bytes")
    print("  source", json.dumps(out_d["source"]))
    for l, f in zip(links, fids):
        fr = model.frames[f]
        print("  %-24s BODY on joint %-22s placement p=%s" % (
            l, model.names[fr.parentJoint], np.round(fr.placement.translation, 6).tolist()))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--preset", choices=sorted(PRESETS), default=None,
                    help="default: talos, unless --urdf is given")
    ap.add_argument("--urdf")
    ap.add_argument("--name")
    ap.add_argument("--out")
    ap.add_argument("--fixed", action="store_true", help="no free-flyer (fixed base)")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--n", type=int)
    ap.add_argument("--links", help="comma-separated BODY frame names")
    a = ap.parse_args()
    if a.preset or a.urdf is None:
        cfg = dict(PRESETS[a.preset or "talos"])
    else:
        cfg = dict(urdf=None, name=None, out=None, seed=11, n=20, links="")
    for k in ("urdf", "name", "out", "seed", "n", "links"):
        if getattr(a, k) is not None:
            cfg[k] = getattr(a, k)
    source = None
    if cfg["urdf"] is None and cfg.get("package"):
        cfg["urdf"], source = package_urdf(*cfg["package"])
    assert cfg["urdf"] and cfg["name"] and cfg["out"], "--urdf needs --name and --out"
    generate(cfg["urdf"], cfg["name"], cfg["out"], fixed=a.fixed or cfg.get("fixed", False),
             seed=cfg["seed"], n=cfg["n"], links=cfg["links"], source=source)


if __name__ == "__main__":
    main()
