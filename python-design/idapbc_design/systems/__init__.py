"""The registered systems: one line each. ``python -m idapbc_design --list`` prints them."""

from __future__ import annotations

from ..system import System
from . import furuta, iwp, nxt, uips

REGISTRY: dict[str, System] = {s.name: s for s in (uips.SYSTEM, iwp.SYSTEM, furuta.SYSTEM, nxt.SYSTEM)}
