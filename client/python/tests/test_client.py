"""The Python client against a real server: reference values, shapes, dtypes, memory layouts,
errors, a killed server, many threads on one client."""

import threading

import numpy as np
import pytest
import torqued

from conftest import reference

TOLERANCE = 1e-9


def relative(got, want):
    got, want = np.asarray(got), np.asarray(want)
    return np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-300)


@pytest.fixture(scope="module")
def panda(server):
    return torqued.Client(instance=server.instance).model("panda")


@pytest.fixture(scope="module")
def samples():
    data = reference("panda_arm.json")["samples"]
    return {key: np.array(data[key], dtype=np.float64) for key in ("q_angle", "v", "a", "tau", "g", "nle", "M", "qdd")}


def test_the_catalog_describes_the_models(server):
    client = torqued.Client(instance=server.instance)
    assert client.models() == ["panda", "ur5", "double_pendulum"]
    panda = client.model("panda")
    assert panda.dof == 7
    assert panda.joint_names[0] == "panda_joint1"
    assert panda.joint_types == ["revolute"] * 7
    assert panda.limits[0] == pytest.approx((-2.8973, 2.8973))
    assert panda.gravity_vector == (0.0, 0.0, -9.81)
    assert panda.mass > 0


def test_single_configurations_match_pinocchio(panda, samples):
    q, v, a = samples["q_angle"], samples["v"], samples["a"]
    for k in range(len(q)):
        assert relative(panda.rnea(q[k], v[k], a[k]), samples["tau"][k]) <= TOLERANCE
        assert relative(panda.gravity(q[k]), samples["g"][k]) <= TOLERANCE
        assert relative(panda.nle(q[k], v[k]), samples["nle"][k]) <= TOLERANCE
        assert relative(panda.mass_matrix(q[k]), samples["M"][k]) <= TOLERANCE
        assert relative(panda.forward(q[k], v[k], samples["tau"][k]), samples["qdd"][k]) <= TOLERANCE


def test_batches_match_pinocchio_and_have_the_right_shapes(panda, samples):
    q, v, a = samples["q_angle"], samples["v"], samples["a"]
    tau = panda.rnea(q, v, a)
    assert tau.shape == (50, 7) and tau.dtype == np.float64
    assert relative(tau, samples["tau"]) <= TOLERANCE
    assert relative(panda.gravity(q), samples["g"]) <= TOLERANCE
    assert relative(panda.nle(q, v), samples["nle"]) <= TOLERANCE
    mass = panda.mass_matrix(q)
    assert mass.shape == (50, 7, 7)
    assert relative(mass, samples["M"]) <= TOLERANCE
    assert relative(panda.forward(q, v, samples["tau"]), samples["qdd"]) <= TOLERANCE
    # A large batch: the server's pool, the same answers.
    big = np.tile(q, (100, 1))
    assert relative(panda.rnea(big, np.tile(v, (100, 1)), np.tile(a, (100, 1))), np.tile(samples["tau"], (100, 1))) <= TOLERANCE


def test_other_dtypes_and_layouts_are_converted(panda, samples):
    q, v, a = samples["q_angle"][:4], samples["v"][:4], samples["a"][:4]
    want = panda.rnea(q, v, a)
    # Fortran order, a strided view, float32 and lists give the same (float32 rounded).
    assert np.array_equal(panda.rnea(np.asfortranarray(q), v, a), want)
    wide = np.zeros((4, 14))
    wide[:, ::2] = q
    assert np.array_equal(panda.rnea(wide[:, ::2], v, a), want)
    assert relative(panda.rnea(q.astype(np.float32), v, a), want) < 1e-5
    assert np.array_equal(panda.rnea(q.tolist(), v.tolist(), a.tolist()), want)
    assert panda.gravity(np.zeros(7, dtype=np.int64)).shape == (7,)


def test_bad_inputs_raise_clear_errors(panda):
    z = np.zeros(7)
    with pytest.raises(TypeError, match="q must hold real numbers"):
        panda.gravity(np.zeros(7, dtype=np.complex128))
    with pytest.raises(TypeError, match="qd must hold real numbers"):
        panda.rnea(z, np.array(["a"] * 7), z)
    with pytest.raises(ValueError, match=r"shape \[6\]"):
        panda.gravity(np.zeros(6))
    with pytest.raises(ValueError, match="holds no configuration"):
        panda.gravity(np.zeros((0, 7)))
    with pytest.raises(ValueError, match="qdd has shape"):
        panda.rnea(np.zeros((2, 7)), np.zeros((2, 7)), np.zeros((3, 7)))
    bad = np.zeros((3, 7))
    bad[2, 4] = np.nan
    with pytest.raises(torqued.NonFiniteInput) as error:
        panda.rnea(np.zeros((3, 7)), bad, np.zeros((3, 7)))
    assert (error.value.config, error.value.field, error.value.index) == (2, "qd", 4)
    assert isinstance(error.value, torqued.Error) and isinstance(error.value, ValueError)
    with pytest.raises(torqued.NonFiniteResult):
        panda.rnea(z, np.full(7, 1e200), z)
    with pytest.raises(torqued.ModelNotFound, match="not served"):
        torqued.Client(instance=panda.__repr__().split('"')[3]).model("nope")
    with pytest.raises(torqued.ServerUnavailable):
        torqued.Client(instance="py_no_such_instance")
    with pytest.raises(ValueError, match="timeout"):
        torqued.Client(instance="x", timeout=0)


def test_many_threads_share_one_client(panda, samples):
    q, v, a = samples["q_angle"], samples["v"], samples["a"]
    failures = []

    def work(seed):
        try:
            rng = np.random.default_rng(seed)
            for _ in range(50):
                k = rng.integers(0, len(q))
                if relative(panda.rnea(q[k], v[k], a[k]), samples["tau"][k]) > TOLERANCE:
                    failures.append(("single", seed, k))
                if relative(panda.gravity(q[: k + 1]), samples["g"][: k + 1]) > TOLERANCE:
                    failures.append(("batch", seed, k))
        except Exception as error:  # noqa: BLE001 - reported below
            failures.append(repr(error))

    threads = [threading.Thread(target=work, args=(seed,)) for seed in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert not any(thread.is_alive() for thread in threads)
    assert failures == []


def test_a_killed_server_is_an_exception_and_a_restart_is_found(fresh_server):
    from conftest import Server

    panda = torqued.Client(instance=fresh_server.instance, reattach_timeout=0.5).model("panda")
    assert panda.gravity(np.zeros(7)).shape == (7,)
    fresh_server.kill()
    with pytest.raises((torqued.ServerGone, torqued.Timeout)):
        panda.gravity(np.zeros(7))
    # A new server on the instance: the same model object reaches it.
    restarted = Server("panda")
    restarted.instance = fresh_server.instance
    restarted.start()
    try:
        assert panda.gravity(np.zeros(7)).shape == (7,)
    finally:
        restarted.stop()


def test_help_says_shapes_and_units():
    text = torqued.Model.rnea.__doc__
    assert "(n, dof)" in text and "N·m" in text and "rad/s²" in text


def test_zero_copy_batches_write_and_read_shared_memory(panda, samples):
    q, v, a = samples["q_angle"], samples["v"], samples["a"]
    batch = panda.batch("rnea", len(q))
    assert len(batch) == len(q)
    # Zero until written, never unwritten memory.
    assert not batch.q.any() and not batch.qdd.any()
    batch.q[:] = q
    batch.qd[:] = v
    batch.qdd[:] = a
    view = batch.q
    result = batch.send()
    assert not view.flags.writeable, "the request's views are read-only once sent"
    tau = result.tau
    assert tau.shape == (len(q), 7) and not tau.flags.writeable
    assert relative(tau, samples["tau"]) <= TOLERANCE
    with pytest.raises(ValueError):
        tau[0, 0] = 1.0
    with pytest.raises(RuntimeError, match="sent already"):
        batch.send()
    # A view outlives its result object safely: it keeps the answer alive.
    del result
    import gc

    gc.collect()
    assert relative(tau, samples["tau"]) <= TOLERANCE
    forward = panda.batch("forward", len(q))
    forward.q[:], forward.qd[:], forward.tau[:] = q, v, samples["tau"]
    assert relative(forward.send().qdd, samples["qdd"]) <= TOLERANCE
    mass = panda.batch("mass_matrix", 2)
    mass.q[:] = q[:2]
    assert mass.send().M.shape == (2, 7, 7)
    # torquectl's spelling of the operation is accepted too.
    assert panda.batch("mass-matrix", 1).send().M.shape == (1, 7, 7)
    with pytest.raises(ValueError, match="no field 'qd'"):
        panda.batch("gravity", 1).qd
    with pytest.raises(ValueError, match="unknown operation"):
        panda.batch("jacobian", 1)


def test_wrenches_friction_and_payloads_match_pinocchio(fresh_server):
    """External wrenches (per call) and a payload change (this thread's handle's) against
    Pinocchio's fext and appendBodyToJoint values; the model version follows each change, and
    another thread's calls (another handle) see neither."""
    data = reference("panda_loads.json")
    s = {k: np.array(v, dtype=np.float64) for k, v in data["samples"].items()}
    links = data["wrench_links"]
    model = torqued.Client(instance=fresh_server.instance).model("panda")
    assert set(links) <= set(model.links)
    for k in range(5):
        wrenches = {link: s["wrenches"][k][6 * j : 6 * j + 6] for j, link in enumerate(links)}
        tau = model.rnea(s["q"][k], s["v"][k], s["a"][k], wrenches=wrenches)
        assert relative(tau, s["tau_wrench"][k]) <= TOLERANCE
        qdd = model.forward(s["q"][k], s["v"][k], s["tau"][k], wrenches=wrenches)
        assert relative(qdd, s["qdd_wrench"][k]) <= TOLERANCE
    # An (n, dof) call carries the loads for every row (the Panda's URDF gives joint
    # friction in <dynamics>, which friction=True switches on).
    both = model.nle(s["q"][:2], s["v"][:2], wrenches=wrenches, friction=True)
    assert both.shape == (2, 7)
    one = model.nle(s["q"][1], s["v"][1], wrenches=wrenches, friction=True)
    assert relative(both[1], one) <= 1e-12
    assert relative(one, model.nle(s["q"][1], s["v"][1], wrenches=wrenches)) > 1e-6
    with pytest.raises(ValueError, match="no link"):
        model.rnea(s["q"][0], s["v"][0], s["a"][0], wrenches={"nowhere": [0.0] * 6})
    payload = data["payload"]
    inertia = np.array(payload["inertia"])
    version = model.set_payload(
        payload["link"],
        payload["mass"],
        tuple(payload["com"]),
        (inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2], inertia[2, 2]),
    )
    assert version == 1
    tau = model.rnea(s["q"][:10], s["v"][:10], s["a"][:10])
    assert relative(tau, s["tau_payload"][:10]) <= TOLERANCE
    assert model.model_version == 1
    seen = {}

    def other_thread():
        seen["tau"] = model.rnea(s["q"][:10], s["v"][:10], s["a"][:10])
        seen["version"] = model.model_version

    thread = threading.Thread(target=other_thread)
    thread.start()
    thread.join()
    assert seen["version"] == 0
    assert relative(seen["tau"], s["tau_payload"][:10]) > 1e-6
    with pytest.raises(torqued.Rejected, match="invalid payload"):
        model.set_payload(payload["link"], -1.0)
    with pytest.raises(torqued.Rejected, match="above the bound"):
        model.set_payload(payload["link"], 1e300)
    assert model.model_version == 1
    assert model.clear_payload(payload["link"]) == 2
