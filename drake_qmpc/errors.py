"""The project's exceptions: one base class, specific subclasses."""


class QmpcError(Exception):
    """Base class of every error drake_qmpc raises on purpose."""


class ConfigError(QmpcError, ValueError):
    """A configuration or scenario file is malformed or names an unknown key."""


class SolverError(QmpcError, RuntimeError):
    """A QP backend could not be set up (not raised for an ordinary failed solve)."""
