"""The bottom floor: names from the ontology (namespaces, IRI conventions), where the shipped
resources are, process-wide runtime settings, the interval primitives, and lazy package
façades. Every layer may import it; it imports no other part of the project.

>>> from kg.base import QS, episode_graph
>>> episode_graph("kitchen-demo")
'https://w3id.org/scenekg/graph/kitchen-demo'
>>> str(QS.Touches)
'https://w3id.org/scenekg/ontology/qs#Touches'
"""

from kg.base.exports import lazy_exports
from kg.base.intervals import maximal_intervals
from kg.base.resources import ontology_dir, ontology_files, queries_dir
from kg.base.runtime import tune_memory, usable_cores
from kg.base.vocab import (
    ACT,
    DATA_BASE,
    GRAPH_BASE,
    ONTOLOGY_GRAPH,
    PREFIXES,
    QS,
    check_episode_id,
    episode_base,
    episode_graph,
    map_base,
    map_graph,
)

__all__ = [
    "ACT",
    "DATA_BASE",
    "GRAPH_BASE",
    "ONTOLOGY_GRAPH",
    "PREFIXES",
    "QS",
    "check_episode_id",
    "episode_base",
    "episode_graph",
    "lazy_exports",
    "map_base",
    "map_graph",
    "maximal_intervals",
    "ontology_dir",
    "ontology_files",
    "queries_dir",
    "tune_memory",
    "usable_cores",
]
