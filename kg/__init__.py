"""scenekg: a knowledge-graph backend for commonsense scene semantics (Suchan & Bhatt).

Data flows one way, and the sub-packages are its floors (``docs/architecture.md``):
``kg.base`` (names and shared helpers) → ``perception`` (sensor files to traces) →
``kg.grounding`` (calculi, maximal intervals, rules) → ``kg.rdf`` (triples) → ``kg.stores``
(Oxigraph or any SPARQL 1.1 server) → ``kg.pipeline`` → ``kg.neem`` / ``kg.validation`` /
``kg.presentation`` → ``kg.demo`` → ``kg.cli``.

The names a user needs are here (``docs/api.md`` has an example per task); each is imported
from its module when first used, so that importing a lower floor never imports this one's
exports (:mod:`kg.base.exports`).

>>> import kg
>>> store = kg.open_store()              # in memory
>>> kg.load_ontology(store) > 1000
True
>>> rows = kg.run_query(store, kg.find_query("entities"))
>>> rows
[]
"""

from kg.base.exports import lazy_exports

__version__ = "0.2.0"

_EXPORTS = {
    # read and perceive a recording
    "open_recording": "kg.pipeline.recording",
    # ground and load
    "ground_recording": "kg.pipeline.recording",
    "GroundedRecording": "kg.pipeline.recording",
    "ground": "kg.pipeline.episode",
    "load_grounded": "kg.pipeline.episode",
    "GroundedEpisode": "kg.pipeline.episode",
    "ground_episode": "kg.grounding.scene",
    # definitions of interactions and permissions (ontology data)
    "load_definitions": "kg.grounding.rules.definitions",
    "RuleSet": "kg.grounding.rules.definitions",
    # stores and questions
    "open_store": "kg.stores.factory",
    "TripleStore": "kg.stores.base",
    "StoreError": "kg.stores.base",
    "load_ontology": "kg.stores.loading",
    "load_files": "kg.stores.loading",
    "find_query": "kg.stores.query_files",
    "run_query": "kg.stores.query_files",
    # export
    "write_neem": "kg.neem.layout",
    # the paper's two examples
    "run_demo": "kg.demo",
}

__all__ = ["__version__", *_EXPORTS]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
