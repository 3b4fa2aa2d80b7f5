"""One episode through grounding and into the store.

:func:`ground` runs :func:`kg.grounding.scene.ground_episode` on a trace (the calculi over the
chosen pairs, the fluents' maximal intervals, the interaction and permission definitions) and
:func:`load_grounded` writes the result as the episode's named graph in one atomic replacement:
the episode and its sensors, entities, observations, fluents, interactions with their grounding,
the derivations that made them, and the poss_at answers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from kg.base.vocab import episode_graph
from kg.grounding.facts import EntityTable, Facts
from kg.grounding.rules.interactions import Evaluation, RuleSet
from kg.grounding.rules.permissions import PermissionResult, RobotPlan
from kg.grounding.scene import ground_episode
from kg.rdf.episode import EpisodeWriter
from kg.rdf.facts import FactsWriter, permission_lines
from kg.rdf.ntriples import chunked
from kg.rdf.provenance import RulesFile, activity_lines, rules_file_lines
from kg.stores.base import TripleStore
from perception.trace import Trace

__all__ = ["GroundedEpisode", "definition_roles", "ground", "load_grounded"]


@dataclass
class GroundedEpisode:
    """One episode after grounding, and what was loaded for it."""

    trace: Trace
    entities: EntityTable
    facts: Facts
    evaluation: Evaluation
    permissions: PermissionResult | None
    writer: EpisodeWriter
    triples: int = 0


def definition_roles(rules: RuleSet) -> dict[str, tuple[str, ...]]:
    """Each defined class with its role IRIs in argument order (what ``FactsWriter`` needs)."""
    return {cls: rules.roles_of(cls) for cls in rules.defined_classes if rules.roles_of(cls)}


def load_grounded(
    store: TripleStore,
    episode: GroundedEpisode,
    rules: RuleSet,
    *,
    observation_stride: int = 1,
    extra_lines: list[str] | None = None,
    rules_files: Sequence[RulesFile] = (),
) -> int:
    """Write one grounded episode into its named graph (atomically); return the triple count.

    ``rules_files`` are the user's rules files whose definitions ``rules`` holds beside the
    shipped ones: the derivation of the interactions records that it used each of them (its
    path and the sha256 of its content, :mod:`kg.rdf.provenance`), as it records every
    definition it applied and, when the engine reports them, its parameters.
    """
    writer = episode.writer
    facts_writer = FactsWriter(writer, definition_roles(rules))
    facts_writer.register(episode.facts)
    facts_writer.register(episode.evaluation.derived)
    used = [d.iri for d in rules.definitions]
    used += [f.iri(writer.base) for f in rules_files]
    comment = "occurrences of the interaction definitions of ontology/activities.ttl"
    if rules_files:
        comment += " and of the rules files " + ", ".join(str(f.path) for f in rules_files)
    parameters = getattr(episode.evaluation, "parameters", None)
    parts = [
        writer.episode_lines(),
        writer.sensor_lines(),
        writer.entity_lines(),
        writer.observation_lines(episode.trace, observation_stride),
        facts_writer.lines(
            episode.facts,
            derivation="fluents",
            comment="maximal intervals of the calculi's "
            "relations between the chosen pairs (kg/grounding/scene.py)",
        ),
        facts_writer.lines(
            episode.evaluation.derived,
            derivation="interactions",
            comment=comment,
            used=used,
        ),
        facts_writer.grounding_lines(episode.evaluation.grounding),
        rules_file_lines(writer.base, rules_files),
        activity_lines(facts_writer.activity_iri("interactions"), parameters=parameters),
        extra_lines or [],
    ]
    if episode.permissions is not None:
        parts.append(permission_lines(facts_writer, episode.permissions, derivation="poss_at"))
    episode.triples = store.replace_graph(
        episode_graph(episode.trace.episode_id),
        chunked(parts),
        source_name=f"episode {episode.trace.episode_id}",
    )
    return episode.triples


def ground(trace: Trace, rules: RuleSet, plan: RobotPlan | None = None) -> GroundedEpisode:
    """Ground ``trace`` with ``rules`` (and a robot ``plan`` for poss_at); nothing is written."""
    entities, facts, evaluation, permissions = ground_episode(trace, rules=rules, plan=plan)
    return GroundedEpisode(trace, entities, facts, evaluation, permissions, EpisodeWriter(trace))
