"""Backends: interchangeable engines that turn a configuration and a trial into a Trajectory."""

from undulate.backends.base import Backend, BackendError, NoOptions, finish_trajectory, get_backend

__all__ = ["Backend", "BackendError", "NoOptions", "finish_trajectory", "get_backend"]
