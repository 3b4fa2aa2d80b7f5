"""Answers and episodes for people: the text report of the demo's questions and the timeline
picture (matplotlib, imported only when a picture is drawn)."""

from kg.presentation.timeline import grounding_facts, plot_timeline

__all__ = ["grounding_facts", "plot_timeline"]
