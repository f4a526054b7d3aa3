"""Robustness over a tolerance box: computed in :mod:`mounttune.review.robustness` (the review stage);
re-exported here for the report modules that read it."""

from __future__ import annotations

from ..review.robustness import MAX_SAMPLES, VEHICLE_MAX_SAMPLES, Robustness, box_samples, grid_points, robustness

__all__ = ["MAX_SAMPLES", "Robustness", "VEHICLE_MAX_SAMPLES", "box_samples", "grid_points", "robustness"]
