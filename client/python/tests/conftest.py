"""A real torqued server for the tests, on a private instance, stopped afterwards.

The server binary is ``$TORQUED_BIN`` or the workspace's ``target/release/torqued`` or
``target/ci/torqued`` (build it
with ``cargo build --release`` first).
"""

import gc
import os
import pathlib
import subprocess
import time
import uuid

import pytest
import torqued

REPO = pathlib.Path(__file__).resolve().parents[3]


def torqued_binary():
    if "TORQUED_BIN" in os.environ:
        path = pathlib.Path(os.environ["TORQUED_BIN"])
    else:
        built = [REPO / "target" / profile / "torqued" for profile in ("release", "ci")]
        path = next((p for p in built if p.exists()), built[0])
    if not path.exists():
        raise RuntimeError(f"{path} is missing: run `cargo build --release` first (or set TORQUED_BIN)")
    return path


class Server:
    def __init__(self, *models, extra=()):
        self.instance = f"py_{os.getpid()}_{uuid.uuid4().hex[:8]}"
        self.models = models or ("panda", "ur5", "double_pendulum")
        self.extra = list(extra)
        self.process = None

    def start(self):
        args = [str(torqued_binary()), "--instance", self.instance, "serve", "--mode", "wait"]
        for model in self.models:
            args += ["--model", model]
        args += self.extra
        self.process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 30
        while True:
            if self.process.poll() is not None:
                raise RuntimeError(f"torqued exited: {self.process.stderr.read().decode()}")
            try:
                torqued.Client(instance=self.instance)
                return self
            except torqued.ServerUnavailable:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)

    def kill(self):
        if self.process and self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def stop(self):
        if self.process and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.kill()
        self.cleanup()

    def cleanup(self):
        """Removes what the instance left (a killed server, clients of this process that were
        still alive when it stopped): no test leaves files behind."""
        gc.collect()
        subprocess.run(
            [str(torqued_binary()), "--instance", self.instance, "cleanup"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=30,
            check=False,
        )


@pytest.fixture(scope="module")
def server():
    server = Server().start()
    yield server
    server.stop()


@pytest.fixture
def fresh_server():
    server = Server("panda").start()
    yield server
    server.stop()


@pytest.fixture(scope="module")
def floating_server():
    """solo12 with a free-flyer root joint, and the fixed Panda."""
    server = Server("solo12", "panda", extra=("--root-joint", "solo12=free-flyer")).start()
    yield server
    server.stop()


def reference(name):
    """A committed reference file (Pinocchio's values) from the engine's test data."""
    import json

    path = REPO / "server" / "dynamics" / "tests" / "data" / name
    return json.loads(path.read_text())
