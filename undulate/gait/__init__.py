"""Gaits: the joint-angle patterns a controller tracks, and the body shapes they imply."""

from undulate.gait.base import GaitSpec
from undulate.gait.kinematics import chain_points_m
from undulate.gait.serpenoid import SerpenoidGait

__all__ = ["GaitSpec", "SerpenoidGait", "chain_points_m"]
