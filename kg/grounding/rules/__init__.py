"""Rules: interaction, fluent and permission definitions read from ontology data
(:func:`load_definitions`), their evaluation with the grounding of every derived row
(:func:`evaluate`), robot control permissions (``poss_at``), and the online engines
(:class:`IncrementalEpisode`: bounded state, equal to batch; :class:`OnlineEpisode`: snapshots
and permissions per window). The semantics is ``docs/rule-language.md`` and
``docs/interactions.md``.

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
from kg.grounding.rules.incremental import IncrementalEpisode, QuantityStream, WindowResult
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
from kg.grounding.rules.quantities import QuantitySeries

__all__ = [
    "DefinitionError",
    "Evaluation",
    "IncrementalEpisode",
    "InteractionDefinition",
    "OnlineEpisode",
    "PermissionAnswer",
    "PermissionDefinition",
    "PermissionResult",
    "QuantitySeries",
    "QuantityStream",
    "RobotPlan",
    "RuleSet",
    "Snapshot",
    "Stream",
    "WindowResult",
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
