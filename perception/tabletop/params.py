"""The named parameters of tabletop segmentation and object tracking (units in the names).

Defaults were tuned on the seeded synthetic scenes and the four mOSD development scenes
(``docs/tabletop.md`` has the measured accuracy); each field says what it controls.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SegmentationParams", "TrackingParams"]


@dataclass(frozen=True)
class SegmentationParams:
    """Per-frame tabletop segmentation (``segmentation.segment_frame``).

    Supporting plane
    ----------------
    plane_sample_points : finite points drawn (seeded, uniformly over pixels) for RANSAC.
    plane_voxel_m : voxel size to which the RANSAC sample is thinned, so that a near surface
        seen by many pixels does not outvote a larger far one (m).
    ransac_hypotheses : plane hypotheses per RANSAC round, scored all at once.
    ransac_distance_m : inlier distance to a plane (m); ~3σ of Kinect noise at 1.5 m.
    ransac_seed : seed of the sampling (the result is deterministic per frame).
    max_planes : planes extracted by sequential RANSAC before one is chosen as the support.
    min_plane_fraction : a plane needs at least this share of the (thinned) sample, else the
        frame has no table.
    max_tilt_deg : a support plane's normal lies within this angle of "up" (−gravity when
        given, else the normal of the largest plane, oriented towards the sensor).
    support_min_ratio : among the horizontal planes with at least this share of the largest
        horizontal plane's inliers, the highest one is the table (so a floor below it, or a
        box lid above it, is not).
    refine_iterations : least-squares refits of the plane on its inliers.

    Points on the table
    -------------------
    min_height_m, max_height_m : height band above the plane that object points occupy (m).
    plane_reuse_fraction : a previous frame's table plane is kept (no RANSAC) when at least this
    share of the points over its extent (within max_height_m of it) still lie on it — a static
    table seen in the map frame, or by a still camera.
    hull_margin_m : the table's extent (convex hull of the plane inliers) grown by this (m).
    exclusion_margin_m : added to the radius of given exclusion spheres (hands) (m).

    Clustering
    ----------
    voxel_m : voxel size for clustering (m); labels go back to every point of a voxel.
    cluster_eps_m : DBSCAN neighbourhood radius between voxel centres (m).
    cluster_min_points : DBSCAN core weight: points (not voxels) in the neighbourhood.
    min_object_points : smaller clusters are dropped (counted) as noise.
    max_object_extent_m : clusters larger than this in any axis are dropped (counted) — not
        a tabletop object (e.g. a person leaning over the table).

    Description
    -----------
    hue_bins : bins of the hue histogram; min_chroma : C*ab below which a point is grey.
    millimetre_median_range_m : see ``perception.pointcloud_io.check_units``.
    """

    plane_sample_points: int = 20000
    plane_voxel_m: float = 0.02
    ransac_hypotheses: int = 256
    ransac_distance_m: float = 0.012
    ransac_seed: int = 0
    max_planes: int = 3
    min_plane_fraction: float = 0.08
    plane_reuse_fraction: float = 0.5
    max_tilt_deg: float = 25.0
    support_min_ratio: float = 0.25
    refine_iterations: int = 2

    min_height_m: float = 0.012
    max_height_m: float = 0.45
    hull_margin_m: float = 0.01
    exclusion_margin_m: float = 0.03

    voxel_m: float = 0.008
    cluster_eps_m: float = 0.02
    cluster_min_points: int = 10
    min_object_points: int = 150
    max_object_extent_m: float = 0.6

    hue_bins: int = 12
    min_chroma: float = 12.0
    millimetre_median_range_m: float = 20.0


@dataclass(frozen=True)
class TrackingParams:
    """Identity tracking across frames (``tracking.ObjectTracker``), in metres and seconds so
    that the same values hold at any cloud rate (30 Hz from a Kinect, 1 Hz from a robot).

    cost = ‖Δcentroid‖ / position_scale_m + ΔE / colour_scale, minimised one-to-one (Hungarian).
    A pair is allowed only if ‖Δcentroid‖ ≤ min(max_distance_m + growth_m_per_s × (seconds
    since the track was last seen), max_gate_m) — an object unseen for longer may have been
    moved further by the hand that hid it — and ΔE ≤ max_colour_delta_e (weighted ΔE of
    ``colour.delta_e``). A track not seen for more than max_missed_s seconds ends; until then it
    keeps its identity (an object hidden by a hand or a person is the same object afterwards).
    frame_rate_hz : the rate assumed when frames come without their times.
    carry_distance_m : a track whose object was last seen within this distance (m) of a tracked
    hand is predicted to move with that hand while it is unseen or moving (a held object);
    a detection may match the last seen position or any point of that carry path.
    """

    position_scale_m: float = 0.05
    colour_scale: float = 10.0
    max_distance_m: float = 0.10
    growth_m_per_s: float = 0.6
    max_gate_m: float = 0.75
    max_colour_delta_e: float = 30.0
    lightness_weight: float = 2.0
    max_missed_s: float = 10.0
    frame_rate_hz: float = 30.0
    carry_distance_m: float = 0.15
