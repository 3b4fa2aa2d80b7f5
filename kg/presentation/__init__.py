"""Answers and episodes for people: the text report and the timeline picture.
"""
