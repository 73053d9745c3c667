"""A truly random (Anderson) boulder terrain, registered as ``anderson`` (``undulate.terrains``)."""

from undulate_anderson.terrain import AndersonTerrain

__all__ = ["AndersonTerrain"]
