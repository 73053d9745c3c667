"""Termination rules: the moments at which a trial ends, and the one reason it records."""

from undulate.termination.base import TerminationContext, TerminationRuleSpec, first_termination
from undulate.termination.rules import ExitRule, FlipRule, OverloadRule, TimeLimitRule, TrappedRule

__all__ = [
    "ExitRule",
    "FlipRule",
    "OverloadRule",
    "TerminationContext",
    "TerminationRuleSpec",
    "TimeLimitRule",
    "TrappedRule",
    "first_termination",
]
