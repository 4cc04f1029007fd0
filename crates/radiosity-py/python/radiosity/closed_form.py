"""Closed-form view factors from Howell's catalogue, for checks and hand calculations."""

from ._radiosity import parallel_rectangles, perpendicular_rectangles

__all__ = ["parallel_rectangles", "perpendicular_rectangles"]
