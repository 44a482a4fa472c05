"""Simulated plants. Each module builds one plant; every plant returns a :class:`Dataset`."""

from .base import Dataset

__all__ = ["Dataset"]
