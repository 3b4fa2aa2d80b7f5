"""Perception: sensor files to observation traces (numpy arrays), no RDF and no grounding.

Skeleton readers (NTU RGB+D, UTKinect-Action3D, MSR Action3D, the project's CSV/JSON), point
clouds (PCD, PLY) and tabletop segmentation and tracking, the transform chain into the map
frame, recordings (``recording.toml``) to one :class:`Trace`, and floor plans from SLAM maps.
It imports only the bottom floor of ``kg`` (``kg.base``: term names, resources, interval
primitives). The names a user needs are here, each imported from its module when first used
(:mod:`kg.base.exports`), so that ``import perception.trace`` stays light.

>>> import perception
>>> rec = perception.read_skeleton_csv
>>> rec.__module__
'perception.readers.skeleton_table'
"""

from kg.base.exports import lazy_exports

_EXPORTS = {
    # what perception hands to grounding
    "Trace": "perception.trace",
    "Entity": "perception.trace",
    "EpisodeInfo": "perception.trace",
    # skeletons
    "SkeletonRecording": "perception.skeleton_recording",
    "ReadReport": "perception.skeleton_recording",
    "SkeletonFormatError": "perception.skeleton_recording",
    "read_ntu_skeleton": "perception.readers.ntu_skeleton",
    "read_utkinect_joints": "perception.readers.kinect_v1",
    "read_utkinect_labels": "perception.readers.kinect_v1",
    "read_msr_action3d": "perception.readers.kinect_v1",
    "read_skeleton_csv": "perception.readers.skeleton_table",
    "read_skeleton_json": "perception.readers.skeleton_table",
    "body_model": "perception.body",
    "skeleton_trace": "perception.skeleton_boxes",
    # point clouds and tabletop objects
    "PointCloud": "perception.pointcloud_io",
    "PointCloudError": "perception.pointcloud_io",
    "read_point_cloud": "perception.pointcloud_io",
    "segment_frame": "perception.tabletop.segmentation",
    "ObjectTracker": "perception.tabletop.tracking",
    # recordings: manifest, transforms, the whole trace
    "Recording": "perception.recording_manifest",
    "ManifestError": "perception.recording_manifest",
    "read_manifest": "perception.recording_manifest",
    "recording_trace": "perception.recording",
    "PerceptionParams": "perception.recording",
    "PerceptionReport": "perception.recording",
    # floor plans
    "FloorPlan": "perception.floorplan.model",
    "extract_floor_plan": "perception.floorplan.pipeline",
    "load_cloud": "perception.floorplan.cloud_input",
    "load_occupancy_map": "perception.floorplan.occupancy",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
