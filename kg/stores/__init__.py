"""Triple stores: the interface, the embedded Oxigraph store, remote SPARQL 1.1 stores, the
factory that picks one, loading RDF files and the shipped ontology, and the `.rq` questions.
"""
