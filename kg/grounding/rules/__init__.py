"""Rules: interaction and permission definitions read from ontology data
(:func:`load_definitions`), their evaluation to a fixpoint with the grounding of every derived
occurrence (:func:`evaluate`), robot control permissions (``poss_at``), and the online engine
that does all of it window by window. The contract is ``docs/interactions.md``.

>>> from kg.grounding.rules import load_definitions
>>> rules = load_definitions()
>>> "https://w3id.org/scenekg/ontology/activities#ReachFor" in rules.defined_classes
True
"""

from kg.grounding.rules.definitions import (
    DefinitionError,
    InteractionDefinition,
    PermissionDefinition,
    RuleSet,
    load_definitions,
)
from kg.grounding.rules.interactions import Evaluation, concat_facts, describe, evaluate
from kg.grounding.rules.online_engine import OnlineEpisode, Snapshot, Stream, batch_episode
from kg.grounding.rules.permissions import (
    PermissionAnswer,
    PermissionResult,
    RobotPlan,
    evaluate_permissions,
    plan_facts,
    poss_at,
    read_plan,
)

__all__ = [
    "DefinitionError",
    "Evaluation",
    "InteractionDefinition",
    "OnlineEpisode",
    "PermissionAnswer",
    "PermissionDefinition",
    "PermissionResult",
    "RobotPlan",
    "RuleSet",
    "Snapshot",
    "Stream",
    "batch_episode",
    "concat_facts",
    "describe",
    "evaluate",
    "evaluate_permissions",
    "load_definitions",
    "plan_facts",
    "poss_at",
    "read_plan",
]
