"""The Drake backend (registry name ``drake``): the robot in the boulder channel on MultibodyPlant.

Importing this package does not import pydrake; the backend imports it when it builds a scene.
"""

from undulate.backends.drake.backend import DrakeBackend
from undulate.backends.drake.options import DrakeOptions

__all__ = ["DrakeBackend", "DrakeOptions"]
