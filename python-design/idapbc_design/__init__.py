"""Symbolic design of the UIPS IDA-PBC and iIDA-PBC controllers.

Builds the model and the controllers in CasADi SX (the math of
``docs/math/uips.md``), derives J_2 from the kinetic PDE (14),
checks every matching residual numerically, and writes the functions as
``idapbc-graph`` JSON (``docs/graph-format.md``).
"""

__version__ = "0.1.0"
