"""Table-tennis humanoid arm on Drake, driven by style-adaptive DMPs."""

from ._resources import data_path, data_root

__all__ = ["data_path", "data_root"]
