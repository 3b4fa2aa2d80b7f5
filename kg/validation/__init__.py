"""Checks of the ontology: static checks (syntax, declarations, labels, definitions, punning,
disjoint-union lists), HermiT reasoning through owlready2, and which terms code and queries
use."""

from kg.validation.ontology import (
    OntologyError,
    Problem,
    ReasoningReport,
    check_ontology_files,
    reason_with_hermit,
    static_problems,
    undeclared_terms,
)
from kg.validation.term_usage import terms_in_text

__all__ = [
    "OntologyError",
    "Problem",
    "ReasoningReport",
    "check_ontology_files",
    "reason_with_hermit",
    "static_problems",
    "terms_in_text",
    "undeclared_terms",
]
