"""A floating base and kinematics through the Python client, against Pinocchio's values
(`solo12_floating.json`, `panda_arm_kinematics.json`): shapes, batches, the layout's errors."""

import numpy as np
import pytest
import torqued

from conftest import reference

TOLERANCE = 1e-9


def relative(got, want):
    got, want = np.asarray(got), np.asarray(want)
    return np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-300)


def samples(name):
    data = reference(name)
    return data, data["samples"]


def test_a_floating_quadruped_matches_pinocchio(floating_server):
    data, s = samples("solo12_floating.json")
    solo = torqued.Client(instance=floating_server.instance).model("solo12")
    assert (solo.nq, solo.nv, solo.dof, solo.root_joint) == (19, 18, 18, "free-flyer")
    q, v, a = (np.array(s[k]) for k in ("q_angle", "v", "a"))
    assert relative(solo.rnea(q, v, a), s["tau"]) <= TOLERANCE
    assert relative(solo.gravity(q), s["gravity"]) <= TOLERANCE
    assert relative(solo.nle(q, v), s["nle"]) <= TOLERANCE
    assert relative(solo.mass_matrix(q).reshape(len(q), -1), s["M"]) <= TOLERANCE
    assert relative(solo.forward(q, v, np.array(s["tau"])), s["qdd"]) <= TOLERANCE
    assert relative(solo.rnea(q[0], v[0], a[0]), s["tau"][0]) <= TOLERANCE
    for link in data["links"]:
        R, p = solo.frame_placement(q, link)
        assert R.shape == (len(q), 3, 3) and p.shape == (len(q), 3)
        want_r = np.array([f[link]["R"] for f in s["frames"]]).reshape(-1, 3, 3)
        assert relative(R, want_r) <= TOLERANCE
        assert relative(p, [f[link]["p"] for f in s["frames"]]) <= TOLERANCE
        for reference_frame, key in (
            ("world", "J_world"),
            ("local", "J_local"),
            ("local-world-aligned", "J_local_world_aligned"),
        ):
            J = solo.jacobian(q, link, reference=reference_frame)
            assert J.shape == (len(q), 6, 18)
            want = np.array([f[link][key] for f in s["frames"]]).reshape(-1, 6, 18)
            assert relative(J, want) <= TOLERANCE
    assert relative(solo.com(q), s["com"]) <= TOLERANCE
    assert relative(solo.com_jacobian(q).reshape(len(q), -1), s["Jcom"]) <= TOLERANCE
    assert solo.com(q[0]).shape == (3,) and solo.com_jacobian(q[0]).shape == (3, 18)


def test_a_fixed_arms_kinematics_match_pinocchio(floating_server):
    data, s = samples("panda_arm_kinematics.json")
    panda = torqued.Client(instance=floating_server.instance).model("panda")
    assert (panda.nq, panda.root_joint) == (7, "fixed")
    q = np.array(s["q_angle"])
    J = panda.jacobian(q[3], "panda_hand")
    assert J.shape == (6, 7)
    assert relative(J, np.array(s["frames"][3]["panda_hand"]["J_local_world_aligned"]).reshape(6, 7)) <= TOLERANCE
    R, p = panda.frame_placement(q[3], "panda_link4")
    assert R.shape == (3, 3) and relative(p, s["frames"][3]["panda_link4"]["p"]) <= TOLERANCE


def test_layout_errors_are_spelled_out(floating_server):
    _, s = samples("solo12_floating.json")
    solo = torqued.Client(instance=floating_server.instance).model("solo12")
    q = np.array(s["q_angle"])
    with pytest.raises(ValueError, match="qx, qy, qz, qw"):
        solo.gravity(q[0][:18])
    bad = q[:4].copy()
    bad[2, 3:7] *= 1.1
    with pytest.raises(torqued.NotUnitQuaternion) as error:
        solo.gravity(bad)
    assert error.value.config == 2 and error.value.field == "q"
    with pytest.raises(ValueError, match="no link"):
        solo.jacobian(q[0], "nowhere")
    with pytest.raises(ValueError, match="reference"):
        solo.jacobian(q[0], "FL_FOOT", reference="body")
