"""The exceptions torqued raises: one base class, ``torqued.Error``.

A server's refusal (``Rejected`` and its subclasses) carries the protocol ``status`` and, where
it has one, the place: ``config`` (the configuration's index in the batch), ``field`` (``"q"``,
``"qd"``, ``"qdd"`` or ``"tau"``) and ``index`` (the dof).
"""


class Error(Exception):
    """Anything that went wrong talking to torqued."""


class ServerUnavailable(Error):
    """No torqued server serves the instance (none started, or it stopped)."""


class ServerGone(Error):
    """The server died while a call was waiting, or none came back within the reattach wait."""


class AttachRefused(Error):
    """The server would not serve a model handle (a model it no longer serves, another number
    of degrees of freedom after a restart, or too many handles at once); the message says why."""


class Timeout(Error, TimeoutError):
    """No answer within the client's timeout (the server is stopped or overloaded)."""


class ModelNotFound(Error, KeyError):
    """The server serves no model of that name."""

    def __str__(self):
        return str(self.args[0]) if self.args else ""


class Rejected(Error):
    """The server refused the request; ``status`` says why, ``config``/``field``/``index`` where."""

    def __init__(self, message, status=None, config=None, field=None, index=None):
        super().__init__(message)
        self.status = status
        self.config = config
        self.field = field
        self.index = index


class NonFiniteInput(Rejected, ValueError):
    """An input value is NaN or infinite (``config``, ``field``, ``index`` say which)."""


class NonFiniteResult(Rejected, ArithmeticError):
    """Finite inputs gave a non-finite result (an overflow; in forward dynamics also a mass
    matrix that is not positive definite)."""


class NotUnitQuaternion(Rejected, ValueError):
    """A free-flyer's base quaternion (``q[3:7]``, scalar last) is not a unit one: its norm is
    off 1 by more than 1e-6 (``config`` names the configuration; ``field`` is ``"q"``)."""


class BatchTooLarge(Rejected, ValueError):
    """More configurations than the server accepts in one request."""


class OutOfMemory(Rejected, MemoryError):
    """The server's shared-memory limit is reached, or /dev/shm has too little room for this
    client to write its request (then ``status`` is None): retry later or with a smaller batch."""
