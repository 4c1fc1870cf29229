"""``python -m idapbc_design`` as a command: a module anywhere on disk (``--module``), its hash,
and every input it cannot use, each one line on standard error and exit status 2, without a
traceback or argparse's usage text."""

import hashlib
import json
import re
import shutil
from pathlib import Path

import pytest

from idapbc_design import __main__ as cli
from idapbc_design import export
from idapbc_design.systems import REGISTRY

from conftest import MODELS

PACKAGE = Path(cli.__file__).resolve().parent


def module_copy(folder: Path, name: str = "rig", system: str = "iwp") -> Path:
    """A shipped module copied out of the package, renamed: its relative imports made absolute,
    as a user's module outside the package writes them."""
    text = (PACKAGE / "systems" / f"{system}.py").read_text(encoding="utf-8")
    text = re.sub(r"^from \.\.", "from idapbc_design.", text, flags=re.M)
    path = folder / f"{name}.py"
    path.write_text(text, encoding="utf-8")
    return path


def run(capsys, *argv: str) -> tuple[int, str]:
    code = cli.main(["--quiet", *argv])
    return code, capsys.readouterr().err


def refused_in_one_line(capsys, *argv: str) -> str:
    code, err = run(capsys, *argv)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and "usage:" not in err, err
    return err.strip()


def test_a_module_outside_the_package_gives_the_shipped_design_with_its_own_hash(tmp_path, capsys):
    mod = module_copy(tmp_path)
    out = tmp_path / "o" / "rig.json"
    code, err = run(capsys, "--module", str(mod), "--out", str(out))
    assert code == 0, err
    fresh, shipped = json.loads(out.read_text()), json.loads((MODELS / "iwp.json").read_text())
    # The same functions as the shipped system: only the sources (the module's file) differ.
    assert fresh["functions"] == shipped["functions"]
    assert fresh["generator"]["script_sha256"] != shipped["generator"]["script_sha256"]
    assert fresh["generator"]["script_sha256"] == export.script_sha256(mod)
    assert (tmp_path / "o" / "rig.design.md").read_text().count("`idapbc design rig.py`") == 1
    # The hash covers the module: one changed byte of it changes the hash ...
    before = export.script_sha256(mod)
    mod.write_text(mod.read_text() + "\n# edited\n")
    assert export.script_sha256(mod) != before
    # ... but not where its folder is.
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    shutil.copy(mod, moved / mod.name)
    assert export.script_sha256(moved / mod.name) == export.script_sha256(mod)


def test_a_shipped_module_is_hashed_by_its_path_in_the_package():
    # The rule before modules outside the package: each file as its package-relative path,
    # NUL, its bytes, NUL, sorted by path; a shipped system's hash must still be that.
    for name in ("uips", "iwp"):
        files = [p for p in PACKAGE.rglob("*.py") if "systems" not in p.relative_to(PACKAGE).parts]
        files.append(PACKAGE / "systems" / f"{name}.py")
        h = hashlib.sha256()
        for p in sorted(files, key=lambda p: p.relative_to(PACKAGE).as_posix()):
            h.update(p.relative_to(PACKAGE).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
        assert export.script_sha256(PACKAGE / "systems" / f"{name}.py") == h.hexdigest()


def test_a_module_that_does_not_import_names_its_file_and_line(tmp_path, capsys):
    bad = tmp_path / "broken.py"
    bad.write_text("import idapbc_design\n\nraise RuntimeError('no rig here\\nsecond line')\n")
    err = refused_in_one_line(capsys, "--module", str(bad), "--out", str(tmp_path / "x.json"))
    assert err == f"idapbc_design: error: {bad}:3: cannot import: RuntimeError: no rig here second line"
    assert "refused" not in err
    syntax = tmp_path / "syntax.py"
    syntax.write_text("def f(:\n")
    err = refused_in_one_line(capsys, "--module", str(syntax), "--out", str(tmp_path / "x.json"))
    assert err.startswith(f"idapbc_design: error: {syntax}:1: cannot import: SyntaxError"), err
    relative = tmp_path / "relative.py"
    relative.write_text("from ..system import System\n")
    err = refused_in_one_line(capsys, "--module", str(relative), "--out", str(tmp_path / "x.json"))
    assert "from idapbc_design.system import" in err, err
    assert not (tmp_path / "x.json").exists()


def test_a_module_without_system_or_with_the_wrong_one(tmp_path, capsys):
    none = tmp_path / "empty.py"
    none.write_text("import idapbc_design\nX = 1\n")
    err = refused_in_one_line(capsys, "--module", str(none), "--out", str(tmp_path / "x.json"))
    assert err.startswith(f"idapbc_design: error: {none}: defines no SYSTEM"), err
    wrong = tmp_path / "wrong.py"
    wrong.write_text("SYSTEM = 3\n")
    err = refused_in_one_line(capsys, "--module", str(wrong), "--out", str(tmp_path / "x.json"))
    assert err == f"idapbc_design: error: {wrong}: SYSTEM is a int, not an idapbc_design.system.System"
    for path, why in ((tmp_path / "missing.py", "no such file"), (tmp_path, "is a directory")):
        err = refused_in_one_line(capsys, "--module", str(path), "--out", str(tmp_path / "x.json"))
        assert err == f"idapbc_design: error: {path}: {why}" + (
            ", not a system module (a .py file)" if path.is_dir() else ""), err


def test_a_module_outside_the_class_is_refused_naming_its_file(tmp_path, capsys):
    mod = module_copy(tmp_path, "outside")
    text = mod.read_text()
    # The iwp's M is constant; make it depend on the wheel angle phi, the non-shape coordinate.
    old = "M=ca.diag(ca.vertcat(I1, I2)),"
    assert text.count(old) == 1
    mod.write_text(text.replace(old, 'M=(1 + 0.1 * ca.cos(s["phi"])) * ca.diag(ca.vertcat(I1, I2)),'))
    err = refused_in_one_line(capsys, "--module", str(mod), "--out", str(tmp_path / "x.json"))
    assert err.startswith(f"idapbc_design: refused: {mod}: iwp: outside the class (M = M(s))"), err
    assert not (tmp_path / "x.json").exists()


def test_an_unknown_system_is_one_line_without_usage(capsys, tmp_path):
    err = refused_in_one_line(capsys, "--model", "nosuch", "--out", str(tmp_path / "x.json"))
    shipped = ", ".join(sorted(REGISTRY))  # the registry's names, not typed again
    assert err == ("idapbc_design: error: no shipped system named 'nosuch'; the shipped systems are "
                   f"{shipped} (or give a system module's path)")
    err = refused_in_one_line(capsys, "--model", "iwp", "--option", "novalue", "--out", str(tmp_path / "x.json"))
    assert err == "idapbc_design: error: --option takes KEY=VALUE, got 'novalue'"


def test_an_output_that_cannot_be_written_is_one_line_before_the_design_runs(tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("")
    err = refused_in_one_line(capsys, "--model", "iwp", "--out", str(a_file / "x.json"))
    assert err == f"idapbc_design: error: cannot write {a_file / 'x.json'}: {a_file} is not a directory"
    err = refused_in_one_line(capsys, "--model", "iwp", "--out", str(tmp_path))
    assert err == f"idapbc_design: error: cannot write {tmp_path}: it is a directory"


def test_write_reports_an_os_error_as_one_line(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("")
    with pytest.raises(cli.UsageError, match=r"^cannot write .*file/x\.json: "):
        cli.write(a_file / "x.json", "{}")
