"""Checks of the ontology: static checks, HermiT reasoning, and which terms code and queries use.
"""
