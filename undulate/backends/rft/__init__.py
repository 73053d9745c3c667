"""The RFT backend: generalized resistive force theory in a drag-anisotropy landscape.

Registered as backend ``rft``. docs/physics/rft.md derives the model, lists the paper's errors
and their corrections, and gives the results.
"""

from undulate.backends.rft.backend import RFTBackend, RFTOptions

__all__ = ["RFTBackend", "RFTOptions"]
