"""Space: the qualitative spatial calculi (RCC, rectangle/block algebra, LR, OPRA, QDC, motion)
and the functions on entity geometry they share (kinematics, contact), vectorised over
time × pairs. Each calculus is a module of its own (``from kg.grounding.space import rcc``);
the package itself exports no names, since the calculi share function names
(``relate_series``, ``converse``, …).
"""

__all__: list[str] = []
