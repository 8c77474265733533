"""torqued: robot dynamics from a torqued server, over shared memory, with numpy arrays.

    import numpy as np, torqued
    client = torqued.Client()                 # instance "torqued" (or $TORQUED_INSTANCE)
    panda = client.model("panda")
    tau = panda.rnea(q, qd, qdd)              # shape (7,) or (n, 7): one request either way
    M = panda.mass_matrix(q)                  # (7, 7) or (n, 7, 7)
    batch = panda.batch("rnea", 4096)         # zero-copy: views onto shared memory
    batch.q[:], batch.qd[:], batch.qdd[:] = Q, QD, QDD
    tau = batch.send().tau                    # read-only view onto the answer

Units are SI: q in rad (m for prismatic joints), q̇ in rad/s, q̈ in rad/s², τ in N·m (N);
vectors are in the model's dof order (``Model.joint_names``). Errors raise subclasses of
``torqued.Error`` (see ``torqued.errors``).
"""

from ._torqued import PROTOCOL_VERSION, Batch, BatchResult, Client, Model
from .errors import (
    AttachRefused,
    BatchTooLarge,
    NotUnitQuaternion,
    Error,
    ModelNotFound,
    NonFiniteInput,
    NonFiniteResult,
    OutOfMemory,
    Rejected,
    ServerGone,
    ServerUnavailable,
    Timeout,
)

__all__ = [
    "PROTOCOL_VERSION",
    "Client",
    "Model",
    "Batch",
    "BatchResult",
    "Error",
    "ServerUnavailable",
    "ServerGone",
    "AttachRefused",
    "Timeout",
    "ModelNotFound",
    "Rejected",
    "NonFiniteInput",
    "NonFiniteResult",
    "BatchTooLarge",
    "NotUnitQuaternion",
    "OutOfMemory",
]
