"""Simulated plants. Each module builds one plant; every plant is a :class:`Plant` (``params``,
``dataset(...)``, ``snapshot(...)``; see :mod:`studylib.plants.base`).

Import a plant from its own module (``from studylib.plants.wrist import WristPlant``). The names
below are also reachable here, each loaded on first use, so importing this package (for
``Dataset``) loads no plant: a study's inputs (``studylib run``'s skip-unchanged check) then
follow only the plants it imports itself.
"""

from ..dataset import Dataset
from .base import Plant

_LAZY = {"WristPlant": "wrist", "MicoPlant": "arms", "FetchPlant": "arms", "Arm2RPlant": "arm2r",
         "FinPlant": "fin", "FlexurePlant": "flexure"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Dataset", "Plant", *_LAZY]
