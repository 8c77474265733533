"""The Python client over Zenoh on loopback (``Client(zenoh=[...])``): Pinocchio's values from a
server that listens on 127.0.0.1 only, batches split across two servers, and the calls that are
not offered over Zenoh refused by name."""

import socket

import numpy as np
import pytest
import torqued
from conftest import Server, reference


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def two_zenoh_servers():
    ports = [free_port(), free_port()]
    servers = [
        Server("panda", extra=("--workers", "1", "--zenoh-listen", f"tcp/127.0.0.1:{port}")).start()
        for port in ports
    ]
    yield [f"tcp/127.0.0.1:{port}" for port in ports]
    for server in servers:
        server.stop()


def test_pinocchio_values_over_zenoh_split_across_two_servers(two_zenoh_servers):
    client = torqued.Client(zenoh=two_zenoh_servers, start_wait=10.0)
    assert "panda" in client.models()
    panda = client.model("panda")
    samples = reference("panda_arm.json")["samples"]
    q, v, a = (np.array(samples[k]) for k in ("q_angle", "v", "a"))
    np.testing.assert_allclose(panda.rnea(q[0], v[0], a[0]), samples["tau"][0], rtol=1e-9, atol=1e-9)
    # A batch large enough to go to both servers.
    reps = 40
    tau = panda.rnea(np.tile(q, (reps, 1)), np.tile(v, (reps, 1)), np.tile(a, (reps, 1)))
    assert tau.shape == (len(q) * reps, 7)
    np.testing.assert_allclose(tau, np.tile(samples["tau"], (reps, 1)), rtol=1e-9, atol=1e-9)
    M = panda.mass_matrix(q)
    np.testing.assert_allclose(M, np.array(samples["M"]), rtol=1e-9, atol=1e-9)


def test_kinematics_and_loads_over_zenoh_equal_the_local_server(two_zenoh_servers):
    remote = torqued.Client(zenoh=two_zenoh_servers, start_wait=10.0).model("panda")
    local_server = Server("panda").start()
    try:
        local = torqued.Client(instance=local_server.instance).model("panda")
        q = np.linspace(-1.0, 1.0, 7 * 5).reshape(5, 7)
        R, p = remote.frame_placement(q, "panda_hand")
        R0, p0 = local.frame_placement(q, "panda_hand")
        np.testing.assert_allclose(R, R0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(p, p0, rtol=1e-12, atol=1e-12)
        J, J0 = remote.jacobian(q, "panda_hand"), local.jacobian(q, "panda_hand")
        np.testing.assert_allclose(J, J0, atol=1e-12)
        np.testing.assert_allclose(remote.com(q), local.com(q), atol=1e-12)
        wrenches = {"panda_hand": [0.0, 0.0, -10.0, 0.0, 0.1, 0.0]}
        np.testing.assert_allclose(
            remote.rnea(q, q, q, wrenches=wrenches), local.rnea(q, q, q, wrenches=wrenches), atol=1e-10
        )
    finally:
        local_server.stop()


def test_what_zenoh_does_not_offer_is_refused_by_name(two_zenoh_servers):
    panda = torqued.Client(zenoh=two_zenoh_servers, start_wait=10.0).model("panda")
    with pytest.raises(NotImplementedError, match="payloads"):
        panda.set_payload("panda_hand", 1.0)
    with pytest.raises(NotImplementedError, match="zero-copy"):
        panda.batch("rnea", 4)
    with pytest.raises(ValueError, match="endpoint"):
        torqued.Client(zenoh=[])
