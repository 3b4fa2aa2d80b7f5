"""RDF terms and the N-Triples writers: episodes (entities, sensors, observations), fluents and
interactions with their grounding and derivations, floor plans. Text out, no store: the
writers yield N-Triples lines that :mod:`kg.rdf.ntriples` chunks for a store's bulk load.
"""

from kg.rdf.episode import DEFAULT_OBSERVATION_RATE_HZ, EpisodeWriter, observation_stride
from kg.rdf.facts import FactsWriter, permission_lines
from kg.rdf.floorplan import floorplan_lines
from kg.rdf.ntriples import chunked
from kg.rdf.sparql_params import bind_parameters
from kg.rdf.terms import nt_iri, to_oxigraph, to_rdflib

__all__ = [
    "DEFAULT_OBSERVATION_RATE_HZ",
    "EpisodeWriter",
    "FactsWriter",
    "bind_parameters",
    "chunked",
    "floorplan_lines",
    "nt_iri",
    "observation_stride",
    "permission_lines",
    "to_oxigraph",
    "to_rdflib",
]
