"""The layout holds: every module imports, no compiled kernel takes a long list, the law reads its settings by name."""

from __future__ import annotations

import ast
import sys
import typing
from pathlib import Path

import mobman_pin

PACKAGE = Path(mobman_pin.__file__).resolve().parent
#: the decorators (and wrappers) that compile a kernel: mobman_pin.jit's
COMPILERS = {"jit", "leaf", "inline_leaf", "parallel", "threaded"}


def test_every_public_name_imports():
    assert sorted(mobman_pin.__all__) == sorted(set(mobman_pin.__all__))
    for name in mobman_pin.__all__:
        assert getattr(mobman_pin, name) is not None, name


def test_every_module_imports_without_a_deprecation():
    """Each module of the package imports on its own, and none warns that it moved (no alias modules are left)."""
    modules = sorted(
        ".".join(("mobman_pin", *p.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__")
        for p in PACKAGE.rglob("*.py") if p.name != "__main__.py"
    )  # fmt: skip
    assert len(modules) >= 50
    code = "import importlib, warnings; warnings.simplefilter('error', DeprecationWarning)\n" + "".join(
        f"importlib.import_module({m!r})\n" for m in modules
    )
    import subprocess

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]


def _compiled_functions():
    """(module path, name, parameter count) of every function of the package that mobman_pin.jit compiles."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "_generated.py":
            continue  # sympy's output: (q, qd, p, L) at most, and not decorated here
        tree = ast.parse(path.read_text())
        wrapped = {  # f = leaf(_f) at module level
            node.value.args[0].id
            for node in tree.body
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Name)
            and node.value.func.id in COMPILERS and node.value.args and isinstance(node.value.args[0], ast.Name)
        }  # fmt: skip
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef):
                continue
            decorated = any(isinstance(d, ast.Name) and d.id in COMPILERS for d in node.decorator_list)
            if decorated or node.name in wrapped:
                out.append((path.relative_to(PACKAGE).as_posix(), node.name, len(node.args.args) + len(node.args.kwonlyargs)))
    return out


def test_no_compiled_function_takes_more_than_twelve_parameters():
    found = _compiled_functions()
    assert len(found) >= 60  # the scan sees the kernels (a broken scan would pass on nothing)
    assert [f for f in found if f[2] > 12] == []


#: the slot names the law's settings once travelled by, in float vectors: c[C_EPS], g[GV_SERVO], crit[0]
SLOT_PREFIXES = ("C_", "GV_")


def _slot_indexed(path: Path) -> list[str]:
    """'file:line text' of every subscript in ``path`` indexed by a settings slot name or ``crit[<int>]``."""
    hits = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Subscript):
            continue
        index = node.slice
        by_slot = isinstance(index, ast.Name) and index.id.startswith(SLOT_PREFIXES)
        by_number = isinstance(node.value, ast.Name) and node.value.id == "crit" and isinstance(index, ast.Constant)
        if by_slot or by_number:
            hits.append(f"{path.relative_to(PACKAGE).as_posix()}:{node.lineno} {ast.unparse(node)}")
    return hits


def test_the_law_reads_its_settings_by_name():
    """No settings vector indexed by slots; the modes are bools and an enum's int, never floats."""
    from mobman_pin.control.law import Law, Modes

    hits = [h for path in sorted(PACKAGE.rglob("*.py")) for h in _slot_indexed(path)]
    assert hits == []
    assert "c" not in Law._fields
    hints = typing.get_type_hints(Modes)
    assert {name: hints[name] for name in Modes._fields if hints[name] not in (bool, int)} == {}
