"""What every plant offers: a small protocol, so a study (or a learner protocol over every plant,
notebook 06) can take any plant without knowing which.

A plant has

- ``params``: its parameters, a frozen dataclass (what its data are keyed on, with its code);
- ``dataset(...)``: the one data method, turning a reference (targets, waypoints, commands, a
  joint path; each plant names its own arguments) into its data: a
  :class:`~studylib.dataset.Dataset`, or the plant's own record where a data set does not fit
  (the fin's ``FinRun`` of force/torque sequences);
- ``snapshot(...)``: an RGB picture of the plant, an (H, W, 3) uint8 array.

``isinstance(plant, Plant)`` checks that the three are there. The data method has one name,
``dataset`` (the fin and the flexure called it ``run`` once). ``Dataset`` is still importable from here (``from studylib.plants.base import
Dataset``); it lives in :mod:`studylib.dataset`.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from ..dataset import Dataset


@runtime_checkable
class Plant(Protocol):
    """A simulated plant: ``params``, ``dataset(...)`` and ``snapshot(...)`` (see the module doc)."""

    params: Any

    def dataset(self, *args, **kwargs) -> Any:
        """The plant's data for a reference (a Dataset, or the plant's own record)."""
        ...

    def snapshot(self, *args, **kwargs) -> Any:
        """An (H, W, 3) uint8 picture of the plant."""
        ...


__all__ = ["Dataset", "Plant"]
