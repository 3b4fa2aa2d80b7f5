"""RDF terms and the N-Triples writers: episodes (entities, sensors, observations), fluents and
interactions with their grounding and derivations (with the rules files they used,
:mod:`kg.rdf.provenance`), floor plans. Text out, no store: the writers yield N-Triples lines
that :mod:`kg.rdf.ntriples` chunks for a store's bulk load; :mod:`kg.rdf.readback` is their
inverse, an episode's tables from the rows of the questions of ``queries/episode/``.
"""

from kg.rdf.episode import DEFAULT_OBSERVATION_RATE_HZ, EpisodeWriter, observation_stride
from kg.rdf.facts import FactsWriter, permission_lines
from kg.rdf.floorplan import floorplan_lines
from kg.rdf.ntriples import chunked
from kg.rdf.provenance import RulesFile
from kg.rdf.readback import StoredEpisode, stored_episode
from kg.rdf.sparql_params import bind_parameters
from kg.rdf.terms import nt_iri, to_oxigraph, to_rdflib

__all__ = [
    "DEFAULT_OBSERVATION_RATE_HZ",
    "EpisodeWriter",
    "FactsWriter",
    "RulesFile",
    "StoredEpisode",
    "bind_parameters",
    "chunked",
    "floorplan_lines",
    "nt_iri",
    "observation_stride",
    "permission_lines",
    "stored_episode",
    "to_oxigraph",
    "to_rdflib",
]
