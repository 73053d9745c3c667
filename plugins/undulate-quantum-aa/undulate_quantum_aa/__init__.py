"""The quantum Aubry-André reference, registered as metric ``quantum_aa`` (``undulate.metrics``)."""

from undulate_quantum_aa.model import (
    eigenstates,
    inverse_participation_ratio,
    lyapunov_exponent,
    mean_ipr,
    reference_curve,
    thouless_exponent,
)
from undulate_quantum_aa.plugin import QuantumAAReference, quantum_aa

__all__ = [
    "QuantumAAReference",
    "eigenstates",
    "inverse_participation_ratio",
    "lyapunov_exponent",
    "mean_ipr",
    "quantum_aa",
    "reference_curve",
    "thouless_exponent",
]
