"""Rules: interaction and permission definitions from ontology data, their matching and
evaluation (batch and windowed).
"""
