"""A system module anywhere on disk: ``idapbc design PATH/module.py``.

The module is any Python file that imports ``idapbc_design`` (``from idapbc_design.system
import ...``, never the package-relative ``from ..system`` of the shipped modules) and binds
``SYSTEM`` to a :class:`~idapbc_design.system.System`, as a shipped module does. It is loaded
under a private name, with its own folder first on ``sys.path`` (so that it can import files
beside it). Whatever stops it from giving a system is a :class:`ModuleError`: one line that
names the file (and the line, for an exception raised while it runs) and the cause.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
import traceback
from pathlib import Path

from .system import System


class ModuleError(Exception):
    """A system module that cannot be used: missing, not importable, or without a ``SYSTEM``."""


def one_line(text: str) -> str:
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


def load(path: Path) -> System:
    """The ``SYSTEM`` of the module at ``path``, or a :class:`ModuleError`."""
    path = Path(path)
    if path.is_dir():
        raise ModuleError(f"{path}: is a directory, not a system module (a .py file)")
    if not path.is_file():
        raise ModuleError(f"{path}: no such file")
    if path.suffix != ".py":
        raise ModuleError(f"{path}: not a Python module (a system module is a .py file)")
    shipped = Path(__file__).resolve().parent / "systems"
    if path.resolve().parent == shipped and path.stem != "__init__":
        # A shipped module, by its path: imported as the package's own (relative imports).
        return load_attr(importlib.import_module(f"{__package__}.systems.{path.stem}"), path)
    name = "idapbc_design_module_" + hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:16]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ModuleError(f"{path}: cannot be loaded as a Python module")
    module = importlib.util.module_from_spec(spec)
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as e:
        raise ModuleError(f"{path}:{e.lineno}: cannot import: SyntaxError: {e.msg}") from None
    except Exception as e:  # noqa: BLE001: any failure of the user's code is reported as one line
        line = next((f.lineno for f in reversed(traceback.extract_tb(e.__traceback__))
                     if Path(f.filename).resolve() == path.resolve()), None)
        where = f"{path}:{line}" if line is not None else str(path)
        hint = ""
        if isinstance(e, ImportError) and "relative import" in str(e):
            hint = " (outside the package, import it by name: `from idapbc_design.system import ...`)"
        raise ModuleError(f"{where}: cannot import: {type(e).__name__}: {one_line(str(e))}{hint}") from None
    finally:
        sys.path.remove(folder)
    return load_attr(module, path)


def load_attr(module, path: Path) -> System:
    """The module's ``SYSTEM``, or a :class:`ModuleError` naming ``path``."""
    system = getattr(module, "SYSTEM", None)
    if system is None:
        raise ModuleError(f"{path}: defines no SYSTEM (a system module binds SYSTEM = System(...), "
                          "see the shipped idapbc_design/systems/*.py)")
    if not isinstance(system, System):
        raise ModuleError(f"{path}: SYSTEM is a {type(system).__name__}, not an idapbc_design.system.System")
    return system
