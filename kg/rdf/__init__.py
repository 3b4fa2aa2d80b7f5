"""RDF terms and the N-Triples writers: episodes, fluents and interactions with their grounding,
floor plans. Text out, no store.
"""
