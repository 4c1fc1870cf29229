"""Constructive design of IDA-PBC and iIDA-PBC controllers for two-coordinate, one-actuator systems.

From each system module's model and a few declared choices (docs/math/constructive.md) it
derives M_d, V_d and z (closed form with sympy, or a certified Chebyshev series), the domain of
the shape coordinate and J_2 (from the kinetic PDE (14)), builds the law in CasADi SX, checks
every matching residual over the domain, and writes the functions as ``idapbc-graph`` JSON
(``docs/graph-format.md``) with a design report beside it.
"""

__version__ = "0.1.0"
