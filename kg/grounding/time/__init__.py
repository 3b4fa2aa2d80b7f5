"""Time: Allen's interval algebra, interval lists and their set operations, maximal intervals of
relation series (batch and online).
"""
