"""The Kinect body model, read from ``ontology/activities.ttl`` (the only list of joint names).

The ontology declares the 25 Kinect v2 joints as classes (``act:SpineBaseJoint`` …) with
``act:kinectJointIndex`` (0..24, SDK ``JointType`` order) and ``act:kinectJointName``; the joints
with a Kinect v1 counterpart also carry ``act:kinectV1JointName`` and ``act:kinectV1JointIndex``
(0..19, from HipCenter to FootRight). Body parts (``act:RightHand`` …) name their joints with
``act:composedOfJoint`` and their point position with ``act:representativeJoint``.

:func:`body_model` parses the ontology once (rdflib, cached) and checks the structure: 25 joints
with indices 0..24, unique names, 20 v1 indices 0..19. Kinect v1 recordings are mapped onto the
v2 joints by :attr:`BodyModel.v1_to_v2`; v2 joints without a v1 counterpart (neck, hand tips,
thumbs) stay masked in v1 recordings, they are never invented.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from rdflib import RDFS, Graph, URIRef
from rdflib.collection import Collection
from rdflib.namespace import OWL

from kg.base.resources import ontology_dir
from kg.base.vocab import ACT

__all__ = ["N_JOINTS_V1", "N_JOINTS_V2", "BodyModel", "BodyModelError", "BodyPart", "body_model"]

N_JOINTS_V2 = 25
N_JOINTS_V1 = 20


class BodyModelError(ValueError):
    """The ontology's body model is inconsistent (wrong joint count, duplicate index …)."""


@dataclass(frozen=True)
class BodyPart:
    """A body part with a skeleton segment: ``class_iri`` (e.g. ``act:RightHand``), its local
    name (``RightHand``), English label, the v2 indices of its ``act:composedOfJoint`` joints
    (sorted) and of its ``act:representativeJoint`` (or ``None``)."""

    class_iri: str
    name: str
    label: str
    joints: tuple[int, ...]
    representative: int | None

    @property
    def entity_suffix(self) -> str:
        """The entity-name suffix of this part (``RightHand`` → ``right_hand``), as the
        synthetic kitchen episode names hands."""
        out = []
        for i, ch in enumerate(self.name):
            if ch.isupper() and i:
                out.append("_")
            out.append(ch.lower())
        return "".join(out)


@dataclass(frozen=True)
class BodyModel:
    """Joints and body parts of the Kinect v2 body, in SDK order.

    ``joint_names[i]`` / ``joint_classes[i]``: name and class IRI of v2 joint ``i``;
    ``v1_joint_names[k]``: name of Kinect v1 joint ``k``; ``v1_to_v2[k]``: the v2 index that v1
    joint ``k`` maps to; ``parts``: the body parts that have ``act:composedOfJoint``;
    ``interaction_parts``: local names of the body-part classes that the shipped interaction
    definitions constrain variables to (``act:variableClass``), unions expanded (``act:Hand`` →
    ``LeftHand``, ``RightHand``).
    """

    joint_names: tuple[str, ...]
    joint_classes: tuple[str, ...]
    v1_joint_names: tuple[str, ...]
    v1_to_v2: tuple[int, ...]
    parts: tuple[BodyPart, ...]
    interaction_parts: tuple[str, ...]

    def joint_index(self, name: str) -> int:
        """v2 index of the joint called ``name`` (``"HandRight"``)."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(
                f"unknown Kinect v2 joint {name!r}; known: {', '.join(self.joint_names)}"
            ) from None

    def part(self, name: str) -> BodyPart:
        """The body part by local class name (``"RightHand"``) or IRI."""
        for p in self.parts:
            if name in (p.name, p.class_iri):
                return p
        raise KeyError(
            f"unknown body part {name!r}; known: {', '.join(p.name for p in self.parts)}"
        )

    @property
    def v2_without_v1(self) -> tuple[int, ...]:
        """v2 joints that no v1 joint maps to (masked in v1 recordings)."""
        mapped = set(self.v1_to_v2)
        return tuple(i for i in range(len(self.joint_names)) if i not in mapped)

    def v1_index_array(self) -> np.ndarray:
        """``v1_to_v2`` as an int64 array (for fancy indexing)."""
        return np.asarray(self.v1_to_v2, dtype=np.int64)


def _local(iri: str) -> str:
    return iri.rsplit("#", 1)[-1]


def _one(g: Graph, s: URIRef, p: URIRef) -> object | None:
    values = list(g.objects(s, p))
    if len(values) > 1:
        raise BodyModelError(f"{_local(str(s))} has {len(values)} values of {_local(str(p))}")
    return values[0] if values else None


def _parse(path: Path) -> BodyModel:
    g = Graph()
    g.parse(path, format="turtle")
    joints: dict[int, tuple[str, str]] = {}
    v1: dict[int, tuple[str, int]] = {}
    for cls, idx in g.subject_objects(ACT.kinectJointIndex):
        i = int(idx.toPython())
        name = _one(g, cls, ACT.kinectJointName)
        if name is None:
            raise BodyModelError(f"{_local(str(cls))} has a joint index but no kinectJointName")
        if i in joints:
            raise BodyModelError(f"Kinect joint index {i} is used twice ({_local(str(cls))})")
        joints[i] = (str(name), str(cls))
        v1_name, v1_idx = _one(g, cls, ACT.kinectV1JointName), _one(g, cls, ACT.kinectV1JointIndex)
        if (v1_name is None) != (v1_idx is None):
            raise BodyModelError(f"{_local(str(cls))}: v1 joint name and index must come together")
        if v1_idx is not None:
            k = int(v1_idx.toPython())
            if k in v1:
                raise BodyModelError(f"Kinect v1 joint index {k} is mapped twice")
            v1[k] = (str(v1_name), i)
    if sorted(joints) != list(range(N_JOINTS_V2)):
        raise BodyModelError(
            f"{path}: expected Kinect v2 joint indices 0..{N_JOINTS_V2 - 1}, got {sorted(joints)}"
        )
    if sorted(v1) != list(range(N_JOINTS_V1)):
        raise BodyModelError(
            f"{path}: expected Kinect v1 joint indices 0..{N_JOINTS_V1 - 1}, got {sorted(v1)}"
        )
    names = tuple(joints[i][0] for i in range(N_JOINTS_V2))
    if len(set(names)) != N_JOINTS_V2:
        raise BodyModelError(f"{path}: Kinect v2 joint names are not unique")
    class_to_index = {joints[i][1]: i for i in joints}

    parts = []
    for cls in sorted(set(g.subjects(ACT.composedOfJoint)), key=str):
        idx = []
        for j in g.objects(cls, ACT.composedOfJoint):
            if str(j) not in class_to_index:
                raise BodyModelError(f"{_local(str(cls))} is composed of a non-joint {j}")
            idx.append(class_to_index[str(j)])
        rep = _one(g, cls, ACT.representativeJoint)
        label = _one(g, cls, RDFS.label)
        parts.append(
            BodyPart(
                str(cls),
                _local(str(cls)),
                str(label) if label is not None else _local(str(cls)),
                tuple(sorted(idx)),
                class_to_index[str(rep)] if rep is not None else None,
            )
        )
    part_names = {p.name for p in parts}

    used: list[str] = []
    for cls in g.objects(None, ACT.variableClass):
        members = [cls]
        for eq in g.objects(cls, OWL.equivalentClass):
            union = _one(g, eq, OWL.unionOf)
            if union is not None:
                members = list(Collection(g, union))
        for m in members:
            if _local(str(m)) in part_names and _local(str(m)) not in used:
                used.append(_local(str(m)))
    return BodyModel(
        joint_names=names,
        joint_classes=tuple(joints[i][1] for i in range(N_JOINTS_V2)),
        v1_joint_names=tuple(v1[k][0] for k in range(N_JOINTS_V1)),
        v1_to_v2=tuple(v1[k][1] for k in range(N_JOINTS_V1)),
        parts=tuple(parts),
        interaction_parts=tuple(sorted(used)),
    )


@lru_cache(maxsize=4)
def body_model(path: str | None = None) -> BodyModel:
    """The body model of ``activities.ttl`` (the shipped one when ``path`` is ``None``),
    parsed once per path."""
    return _parse(Path(path) if path is not None else ontology_dir() / "activities.ttl")
