"""The ``scenekg`` command (``scenekg --help``): ``demo``, ``ground``, ``evaluate``,
``floorplan``, ``load``, ``query``, ``export``, ``neem``, ``validate``."""

from kg.cli.main import main

__all__ = ["main"]
