"""The replay backend: recorded hardware logs and exported runs, through the log readers."""

from undulate.backends.replay.backend import ReplayBackend, resolve_file_sets
from undulate.backends.replay.options import ReplayOptions

__all__ = ["ReplayBackend", "ReplayOptions", "resolve_file_sets"]
