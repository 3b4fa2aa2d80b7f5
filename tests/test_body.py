"""The body model read from activities.ttl: joint order, v1 mapping, body parts."""

from __future__ import annotations

import pytest

from kg.base.vocab import ACT
from perception.body import N_JOINTS_V1, N_JOINTS_V2, body_model

# Independent of the ontology: the Kinect v2 JointType order (also in the NTU SOURCE.md) and the
# Kinect v1 SDK order (UTKinect SOURCE.md).
V2 = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
]
V1 = [
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
]


def test_v2_joint_order_and_classes():
    m = body_model()
    assert len(m.joint_names) == N_JOINTS_V2 == 25
    assert list(m.joint_names) == V2
    assert m.joint_classes[0] == str(ACT.SpineBaseJoint)
    assert m.joint_classes[24] == str(ACT.ThumbRightJoint)
    assert body_model() is m  # cached


def test_v1_mapping():
    m = body_model()
    assert list(m.v1_joint_names) == V1 and len(V1) == N_JOINTS_V1
    mapped = {V1[k]: m.joint_names[v] for k, v in enumerate(m.v1_to_v2)}
    assert mapped["HipCenter"] == "SpineBase"
    assert mapped["Spine"] == "SpineMid"
    assert mapped["ShoulderCenter"] == "SpineShoulder"
    assert all(mapped[n] == n for n in V1 if n not in ("HipCenter", "Spine", "ShoulderCenter"))
    assert [m.joint_names[i] for i in m.v2_without_v1] == [
        "Neck", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"
    ]  # fmt: skip


def test_parts_from_composed_of_joint():
    m = body_model()
    hand = m.part("RightHand")
    assert {m.joint_names[i] for i in hand.joints} == {
        "WristRight", "HandRight", "HandTipRight", "ThumbRight"
    }  # fmt: skip
    assert m.joint_names[hand.representative] == "HandRight"
    assert hand.entity_suffix == "right_hand"
    assert m.part(str(ACT.LeftHand)).name == "LeftHand"
    assert m.interaction_parts == ("LeftHand", "RightHand")
    with pytest.raises(KeyError, match="unknown body part"):
        m.part("Tail")
    with pytest.raises(KeyError, match="unknown Kinect v2 joint"):
        m.joint_index("Tail")
