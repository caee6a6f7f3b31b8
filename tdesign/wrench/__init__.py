"""Loads at P: wrench-feasible workspace and capacity margin.

``sets``
    The wrench sets (a box of forces and moment, a disc of forces) and their parsing.
``closed_form``
    Tension ranges and capacity margin where ``W`` is regular, batched.
``conic``
    Clarabel LP (box) and SOCP (disc, capacity margin), exact at singular poses too.
``reference``
    The same programs in cvxpy, pose by pose: the readable reference of the tests.
``maps``
    Poses, torus grids and the plane: closed form where trusted, Clarabel elsewhere.
"""

from tdesign.wrench.sets import ForceDisc, WrenchBox, WrenchSet, parse_box, parse_disc

__all__ = ["ForceDisc", "WrenchBox", "WrenchSet", "parse_box", "parse_disc"]
