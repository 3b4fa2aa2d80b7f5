"""Facts (fluent intervals and interaction occurrences) and their grounding as N-Triples.

Fluent facts become n-ary fluent nodes (``{base}fluent/{id}``) typed by their relation class,
with ``qs:subject`` / ``qs:object`` / ``qs:reference`` and ``qs:holdsIn``. Interaction facts
become occurrence nodes (``{base}interaction/{id}``) typed by their interaction class, with
their participants in the roles of the class's definition (``qs:agent``, ``qs:patient``, …)
and ``qs:occursIn``. Every derived fact links to the facts it was grounded in with
``qs:groundedIn`` (aligned ⊑ ``prov:wasDerivedFrom``), and to the derivation that produced it
with ``prov:wasGeneratedBy``; the derivation ``prov:used`` the definitions it applied. So "why
do you say person 1 reached for the bread?" is answered by following ``qs:groundedIn``.

Interval nodes (``{base}interval/{id}``) carry seconds, exact frames and ``qs:timeBucket``s; an
interval still open when the data ended is a ``qs:OpenInterval`` without an end.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping

import numpy as np

from kg.base.vocab import ACT, QS
from kg.grounding.facts import NO_ARG, Facts, Grounding
from kg.rdf.episode import EpisodeWriter
from kg.rdf.ntriples import (
    COMMENT,
    LABEL,
    PROV_ACTIVITY,
    PROV_GENERATED_BY,
    PROV_USED,
    RDF_TYPE,
    double,
    integer,
    ref,
    string,
    time_buckets,
)
from kg.rdf.terms import nt_iri

__all__ = ["FLUENT_ARGUMENTS", "FactsWriter", "argument_properties", "permission_lines"]

#: The argument properties of a fluent node, in position order (``Facts.args`` columns).
FLUENT_ARGUMENTS = (str(QS.subject), str(QS.object), str(QS.reference))
# The engine's reasons name one frame and internal fact ids; a graph node covers a whole
# segment and links its facts, so both are dropped from the stored text.
_AT_FRAME = re.compile(r" (?:at|holds at) frame \d+")
_FACT_REF = re.compile(r" #\d+")


def argument_properties(roles: Mapping[str, tuple[str, ...]], type_iri: str) -> tuple[str, ...]:
    """The properties that carry a fact's arguments, in position order (``Facts.args``): the
    roles of the definition of ``type_iri`` in ``roles``, else the fluent arguments
    ``qs:subject`` / ``qs:object`` / ``qs:reference``. The writer and the read-back
    (:mod:`kg.rdf.readback`) both use it, so they agree.

    >>> argument_properties({}, "https://example.org/AnyFluent")[0]
    'https://w3id.org/scenekg/ontology/qs#subject'
    """
    return roles.get(type_iri, FLUENT_ARGUMENTS)


class FactsWriter:
    """Writes facts of one episode; ``roles`` maps each defined class to its role IRIs.

    A fact whose type is defined with participant roles (``qs:agent``, ``qs:patient``, …) is an
    interaction occurrence (``qs:occursIn``); any other fact is a fluent (``qs:holdsIn``),
    including fluents derived by a definition whose roles are the fluent arguments
    ``qs:subject`` / ``qs:object`` / ``qs:reference`` (e.g. ``act:PassingInPlannedDirection``).
    """

    def __init__(self, episode: EpisodeWriter, roles: Mapping[str, tuple[str, ...]]) -> None:
        self.episode = episode
        self.roles = dict(roles)
        self.interaction_classes = {
            cls for cls, props in self.roles.items() if not set(props) <= set(FLUENT_ARGUMENTS)
        }
        self._kind: dict[int, str] = {}

    def fact_iri(self, fact_id: int) -> str:
        """The node of a fact (``<…/fluent/<id>>`` or ``<…/interaction/<id>>``), N-Triples form."""
        kind = self._kind.get(int(fact_id), "fluent")
        return f"<{self.episode.base}{kind}/{int(fact_id)}>"

    def activity_iri(self, derivation: str) -> str:
        """The derivation's ``prov:Activity`` (``{base}derivation/<derivation>``), plain IRI."""
        return f"{self.episode.base}derivation/{derivation}"

    def argument_properties(self, type_iri: str) -> tuple[str, ...]:
        """The properties of a fact of ``type_iri``'s arguments, in position order: the roles
        of its definition, else ``qs:subject`` / ``qs:object`` / ``qs:reference``."""
        return argument_properties(self.roles, type_iri)

    def known(self, kinds: Mapping[int, str]) -> None:
        """Remember facts already in the graph: fact id → ``"fluent"`` or ``"interaction"``
        (the node kind they were written as), so grounding links to them name those nodes."""
        for fid, kind in kinds.items():
            if kind not in ("fluent", "interaction"):
                raise ValueError(f"fact {fid}: unknown node kind {kind!r}")
            self._kind[int(fid)] = kind

    def register(self, facts: Facts) -> None:
        """Remember which ids are interactions, so grounding links name the right nodes."""
        interaction_types = np.array(
            [t in self.interaction_classes for t in facts.types], dtype=bool
        )
        if interaction_types.size:
            is_interaction = interaction_types[facts.type]
            for fid, inter in zip(facts.fact_id.tolist(), is_interaction.tolist(), strict=True):
                self._kind[fid] = "interaction" if inter else "fluent"

    def lines(
        self,
        facts: Facts,
        *,
        derivation: str,
        comment: str,
        used: Iterable[str] = (),
    ) -> Iterator[str]:
        """Triples of every fact in ``facts``, generated by the derivation called ``derivation``."""
        self.register(facts)
        ep = self.episode
        activity = nt_iri(self.activity_iri(derivation))
        yield f"{activity} {RDF_TYPE} {PROV_ACTIVITY} ."
        yield f"{activity} {LABEL} {string(derivation)} ."
        yield f"{activity} {COMMENT} {string(comment)} ."
        yield f"{activity} {PROV_USED} {ep.episode_iri} ."
        for iri in used:
            yield f"{activity} {PROV_USED} {nt_iri(iri)} ."
        rate = ep.episode.frame_rate
        observed_until = ep.episode.n_frames / rate
        classes = [nt_iri(t) for t in facts.types]
        arg_props = [[nt_iri(p) for p in self.argument_properties(t)] for t in facts.types]
        is_interaction = [t in self.interaction_classes for t in facts.types]
        bucket = ref(QS.timeBucket)
        # the terms once, not per fact (a namespace lookup builds a URIRef)
        occurs_in, holds_in = ref(QS.occursIn), ref(QS.holdsIn)
        open_iv, closed_iv = ref(QS.OpenInterval), ref(QS.TimeInterval)
        p_begin, p_begin_frame = ref(QS.begin), ref(QS.beginFrame)
        p_end, p_end_frame = ref(QS.end), ref(QS.endFrame)
        rows = zip(
            facts.fact_id.tolist(),
            facts.type.tolist(),
            facts.args.tolist(),
            facts.begin.tolist(),
            facts.end.tolist(),
            facts.open_end.tolist(),
            strict=True,
        )
        for fid, t, args, b, e, is_open in rows:
            node = self.fact_iri(fid)
            iv = f"<{ep.base}interval/{fid}>"
            time_prop = occurs_in if is_interaction[t] else holds_in
            out = [f"{node} {RDF_TYPE} {classes[t]} .", f"{node} {time_prop} {iv} ."]
            out.append(f"{node} {PROV_GENERATED_BY} {activity} .")
            for prop, arg in zip(arg_props[t], args, strict=False):
                if arg != NO_ARG:
                    out.append(f"{node} {prop} {ep.entity_iri(arg)} .")
            out.append(f"{iv} {RDF_TYPE} {open_iv if is_open else closed_iv} .")
            out.append(f"{iv} {p_begin} {double(b / rate)} .")
            out.append(f"{iv} {p_begin_frame} {integer(b)} .")
            if not is_open:
                out.append(f"{iv} {p_end} {double(e / rate)} .")
                out.append(f"{iv} {p_end_frame} {integer(e)} .")
            first, last = time_buckets(b / rate, observed_until if is_open else e / rate)
            out.extend(f"{iv} {bucket} {integer(k)} ." for k in range(first, last + 1))
            yield "\n".join(out)

    def grounding_lines(self, grounding: Grounding) -> Iterator[str]:
        """``qs:groundedIn`` links from each derived fact to the facts it was matched with."""
        grounded = ref(QS.groundedIn)
        pairs = zip(grounding.derived.tolist(), grounding.source.tolist(), strict=True)
        for derived, source in pairs:
            yield f"{self.fact_iri(derived)} {grounded} {self.fact_iri(source)} ."


def permission_lines(facts_writer: FactsWriter, result, *, derivation: str) -> Iterator[str]:
    """The poss_at answers of a ``PermissionResult`` as permission-state fluents.

    Each maximal segment of one action binding becomes an ``act:ActionPossible`` or
    ``act:ActionBlocked`` node with ``qs:subject`` the bound structure, ``act:forAction``,
    ``act:permissionKind``, the persons concerned, and ``qs:groundedIn`` its blocking or
    excusing facts.
    """

    ep = facts_writer.episode
    rate = ep.episode.frame_rate
    activity = f"<{ep.base}derivation/{derivation}>"
    yield f"{activity} {RDF_TYPE} {PROV_ACTIVITY} ."
    yield f"{activity} {LABEL} {string(derivation)} ."
    yield f"{activity} {PROV_USED} {ep.episode_iri} ."
    grounded = ref(QS.groundedIn)
    for item in result.items:
        action = item.definition.defines
        local = action.rsplit("#", 1)[-1]
        binding = "/".join(item.binding_names)
        yield f"{activity} {PROV_USED} {nt_iri(item.definition.iri)} ."
        for k, seg in enumerate(item.segments):
            node = f"<{ep.base}permission/{local}/{binding}/{k}>"
            iv = f"<{ep.base}interval/permission/{local}/{binding}/{k}>"
            cls = ACT.ActionPossible if seg.permitted else ACT.ActionBlocked
            out = [
                f"{node} {RDF_TYPE} {ref(cls)} .",
                f"{node} {ref(ACT.forAction)} {nt_iri(action)} .",
                f"{node} {ref(ACT.permissionKind)} {string(seg.kind)} .",
                f"{node} {ref(QS.holdsIn)} {iv} .",
                f"{node} {PROV_GENERATED_BY} {activity} .",
            ]
            out += [f"{node} {ref(QS.subject)} {ep.entity_iri(e)} ." for e in item.binding]
            out += [f"{node} {ref(ACT.concernsPerson)} {ep.entity_iri(w)} ." for w in seg.who]
            reasons = seg.blocking if not seg.permitted else seg.excusing
            out += [f"{node} {grounded} {facts_writer.fact_iri(f)} ." for f in reasons]
            reason = _FACT_REF.sub("", _AT_FRAME.sub("", item.at(seg.begin).reason))
            out.append(f"{node} {ref(ACT.permissionReason)} {string(reason)} .")
            out.append(f"{iv} {RDF_TYPE} {ref(QS.TimeInterval)} .")
            out.append(f"{iv} {ref(QS.begin)} {double(seg.begin / rate)} .")
            out.append(f"{iv} {ref(QS.beginFrame)} {integer(seg.begin)} .")
            out.append(f"{iv} {ref(QS.end)} {double(seg.end / rate)} .")
            out.append(f"{iv} {ref(QS.endFrame)} {integer(seg.end)} .")
            first, last = time_buckets(seg.begin / rate, seg.end / rate)
            out += [f"{iv} {ref(QS.timeBucket)} {integer(b)} ." for b in range(first, last + 1)]
            yield "\n".join(out)
