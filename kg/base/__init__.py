"""The bottom floor: names from the ontology (namespaces, IRI conventions), where the shipped
resources are, process-wide runtime settings and the interval primitives. Every layer may
import it; it imports no other part of the project.
"""
