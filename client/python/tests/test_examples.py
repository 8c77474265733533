"""The examples in client/python/examples, run as scripts against a real server."""

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("script", ["numpy_batch.py", "against_pinocchio.py"])
def test_the_example_runs(server, script):
    env = dict(os.environ, TORQUED_INSTANCE=server.instance)
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--count", "512"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip(), "the example printed nothing"
    if script == "numpy_batch.py":
        assert "tau shape (512, 7)" in run.stdout and "configurations/s" in run.stdout
