"""Seeded generators of sensor data with ground truth in grounding terms: the demo episodes
(making a sandwich; a building with a robot plan), skeleton recordings with scripted
interactions, ray-cast RGB-D tabletop frames, both written as a recording folder
(``python -m kg.synthetic.rgbd OUT``), building scans, and a CAVIAR-sized surveillance stream
(tracked persons and objects, for long-term activity definitions). They sit above perception
and grounding; each name is imported from its module when first used (:mod:`kg.base.exports`).
"""

from kg.base.exports import lazy_exports

_EXPORTS = {
    "make_kitchen_episode": "kg.synthetic.kitchen",
    "make_navigation_episode": "kg.synthetic.building",
    "building_floor_plan": "kg.synthetic.building",
    "robot_plan": "kg.synthetic.building",
    "make_skeleton_scene": "kg.synthetic.skeletons",
    "make_long_recording": "kg.synthetic.skeletons",
    "render_frame": "kg.synthetic.tabletop",
    "random_scene": "kg.synthetic.tabletop",
    "write_synthetic_recording": "kg.synthetic.rgbd",
    "make_building_scan": "kg.synthetic.scan",
    "surveillance_stream": "kg.synthetic.surveillance",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
