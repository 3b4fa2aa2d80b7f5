"""Seeded generators of sensor data with ground truth in grounding terms (demo episodes, skeleton
recordings, RGB-D tabletop frames, building scans). They sit above perception and grounding.
"""
