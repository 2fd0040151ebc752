"""The compiled kernels' inlined helpers stay one level deep where arrays pass: numba
inlines a helper into a kernel cleanly, but a helper inlined into another helper leaves an
atomic reference count on the arrays it passes in every iteration of the kernel's loop
(``claims_kernels``' docstring has the measurement)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import ehgrn

KERNEL_FILES = sorted(Path(ehgrn.__file__).parent.rglob("*_kernels.py"))


def _inlined_helpers(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {
        node.name: node
        for node in tree.body
        if isinstance(node, ast.FunctionDef)
        and any("inline" in ast.unparse(decorator) for decorator in node.decorator_list)
    }


def _takes_arrays(helper: ast.FunctionDef) -> bool:
    return any(
        argument.annotation is not None and "ndarray" in ast.unparse(argument.annotation)
        for argument in helper.args.args
    )


def nested_array_helpers(source: str) -> list[tuple[str, str]]:
    """(helper, callee) for each inlined helper that calls an inlined helper taking arrays."""
    helpers = _inlined_helpers(ast.parse(source))
    return [
        (name, call.func.id)
        for name, helper in helpers.items()
        for call in ast.walk(helper)
        if isinstance(call, ast.Call)
        and isinstance(call.func, ast.Name)
        and call.func.id in helpers
        and _takes_arrays(helpers[call.func.id])
    ]


def test_the_kernel_files_are_found() -> None:
    assert {path.name for path in KERNEL_FILES} >= {"claims_kernels.py", "message_kernels.py"}


@pytest.mark.parametrize("path", KERNEL_FILES, ids=lambda path: path.name)
def test_no_inlined_helper_passes_arrays_to_another(path: Path) -> None:
    assert nested_array_helpers(path.read_text()) == []


def test_the_check_finds_a_nested_helper() -> None:
    source = """
@numba.njit(inline="always")
def _lookup(keys: np.ndarray, key: int) -> int:
    return keys[key]

@numba.njit(inline="always")
def _scaled(x: float) -> float:
    return 2 * x

@numba.njit(inline="always")
def _has(keys: np.ndarray, key: int) -> bool:
    return _lookup(keys, key) > _scaled(0.0)
"""
    assert nested_array_helpers(source) == [("_has", "_lookup")]
