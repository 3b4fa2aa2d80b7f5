"""Space: entity geometry and the qualitative spatial calculi (RCC, rectangle/block algebra, LR,
OPRA, QDC, kinematics and motion), vectorised over time × pairs.
"""
