"""Type stubs of torqued's extension module (see the package docstring for units)."""

from typing import Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.NDArray[np.floating], npt.NDArray[np.integer], Sequence[float], Sequence[Sequence[float]]]

PROTOCOL_VERSION: int

class Model:
    """A served model; arrays of shape (dof,) or (n, dof), float64 results, SI units."""

    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def nv(self) -> int:
        """Entries of q̇, q̈, τ (= dof)."""
    @property
    def nq(self) -> int:
        """Entries of q: dof, or dof + 1 with a free-flyer ([x, y, z, qx, qy, qz, qw, joints...])."""
    @property
    def root_joint(self) -> str:
        """'fixed' or 'free-flyer'."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_types(self) -> list[str]: ...
    @property
    def limits(self) -> list[Tuple[Optional[float], Optional[float]]]: ...
    @property
    def gravity_vector(self) -> Tuple[float, float, float]: ...
    @property
    def mass(self) -> float: ...
    @property
    def links(self) -> list[str]: ...
    @property
    def model_version(self) -> int: ...
    def rnea(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        *,
        wrenches: Optional[Mapping[str, Sequence[float]]] = None,
        friction: Optional[bool] = None,
    ) -> npt.NDArray[np.float64]:
        """τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (N·m, N); shape (dof,) or (n, dof). wrenches:
        {link: (fx, fy, fz, mx, my, mz)} in the link frame (N, N·m); friction on/off/None."""
    def frame_placement(
        self, q: ArrayLike, link: str
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """world_from_link: (R (3, 3), p (3,)), or ((n, 3, 3), (n, 3)) for q of shape (n, nq); m."""
    def jacobian(
        self, q: ArrayLike, link: str, reference: str = "local-world-aligned"
    ) -> npt.NDArray[np.float64]:
        """The frame Jacobian (6, nv) or (n, 6, nv), rows [linear; angular]; reference world,
        local or local-world-aligned (Pinocchio's ReferenceFrame)."""
    def com(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """The centre of mass in the world (m): (3,) or (n, 3)."""
    def com_jacobian(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """The centre of mass's Jacobian: (3, nv) or (n, 3, nv)."""
    def gravity(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """g(q) (N·m, N); shape (dof,) or (n, dof)."""
    def mass_matrix(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """M(q): (dof, dof) or (n, dof, dof)."""
    def nle(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        *,
        wrenches: Optional[Mapping[str, Sequence[float]]] = None,
        friction: Optional[bool] = None,
    ) -> npt.NDArray[np.float64]:
        """C(q, q̇) q̇ + g(q) (N·m, N); shape (dof,) or (n, dof)."""
    def forward(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        *,
        wrenches: Optional[Mapping[str, Sequence[float]]] = None,
        friction: Optional[bool] = None,
    ) -> npt.NDArray[np.float64]:
        """q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) (rad/s², m/s²); shape (dof,) or (n, dof)."""
    def set_payload(
        self,
        link: str,
        mass: float,
        com: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        inertia: Tuple[float, float, float, float, float, float] = (0.0,) * 6,
    ) -> int:
        """Fix a payload to a link (kg, m, kg·m²) for this thread's calls on the model (every
        client's under the server's --shared-payloads); returns the new model version."""
    def clear_payload(self, link: str) -> int:
        """Remove a link's payload (this thread's); returns the new model version."""
    def batch(self, op: str, n: int) -> "Batch":
        """A zero-copy batch of n configurations: op rnea, gravity, mass_matrix, nle, forward."""

class BatchResult:
    """The answer to a Batch, read in place (read-only views, valid while this object lives)."""

    def __len__(self) -> int: ...
    @property
    def values(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau(self) -> npt.NDArray[np.float64]: ...
    @property
    def qdd(self) -> npt.NDArray[np.float64]: ...
    @property
    def M(self) -> npt.NDArray[np.float64]: ...
    @property
    def compute_seconds(self) -> float: ...

class Batch:
    """A batch written in place: writeable (n, dof) views onto the request's shared memory."""

    def __len__(self) -> int: ...
    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def qd(self) -> npt.NDArray[np.float64]: ...
    @property
    def qdd(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau(self) -> npt.NDArray[np.float64]: ...
    def field(self, name: str) -> npt.NDArray[np.float64]: ...
    def send(self) -> BatchResult: ...

class Client:
    """A connection to a torqued instance, usable from many threads."""

    def __init__(
        self,
        instance: Optional[str] = None,
        timeout: float = 5.0,
        reattach_timeout: float = 2.0,
        zenoh: Optional[list[str]] = None,
        fleet: str = "default",
        start_wait: float = 0.0,
    ) -> None: ...
    @property
    def instance(self) -> str: ...
    @property
    def max_batch(self) -> int: ...
    def models(self) -> list[str]: ...
    def model(self, name: str) -> Model: ...
