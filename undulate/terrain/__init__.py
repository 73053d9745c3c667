"""Terrains: the course every backend and viewer sees, computed once by shared code."""

from undulate.terrain.aubry_andre import GOLDEN_BETA, AubryAndreTerrain
from undulate.terrain.base import TerrainSpec
from undulate.terrain.channel import BoulderChannelTerrain
from undulate.terrain.drag_landscape import DragLandscapeTerrain
from undulate.terrain.layout import BoulderRow, TerrainLayout

__all__ = [
    "GOLDEN_BETA",
    "AubryAndreTerrain",
    "BoulderChannelTerrain",
    "BoulderRow",
    "DragLandscapeTerrain",
    "TerrainLayout",
    "TerrainSpec",
]
