"""A MuJoCo backend for undulate, registered as ``mujoco`` by the ``undulate.backends`` entry point.

Importing this package does not import MuJoCo; the backend does when it runs a trial.
"""

from undulate_mujoco.backend import MuJoCoBackend
from undulate_mujoco.options import MuJoCoOptions

__all__ = ["MuJoCoBackend", "MuJoCoOptions"]
