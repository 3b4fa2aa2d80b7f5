"""The pipeline: ground a trace or a recording and load it into a store as one episode graph.
"""
