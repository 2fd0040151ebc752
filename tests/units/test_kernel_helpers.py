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


def _inlined(decorator: ast.expr) -> bool:
    """Whether a decorator is a call with ``inline="always"``."""
    return isinstance(decorator, ast.Call) and any(
        keyword.arg == "inline"
        and isinstance(keyword.value, ast.Constant)
        and keyword.value.value == "always"
        for keyword in decorator.keywords
    )


def _inlined_helpers(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {
        node.name: node
        for node in tree.body
        if isinstance(node, ast.FunctionDef) and any(map(_inlined, node.decorator_list))
    }


def _takes_arrays(helper: ast.FunctionDef) -> bool:
    """Whether a parameter is (or, unannotated, may be) an array."""
    arguments = helper.args
    return any(
        argument.annotation is None or "ndarray" in ast.unparse(argument.annotation).lower()
        for argument in (*arguments.posonlyargs, *arguments.args, *arguments.kwonlyargs)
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

@njit(inline="always")
def _first(values: NDArray) -> float:
    return values[0]

@numba.njit(inline="always")
def _unannotated(values, key):
    return values[key]

@numba.njit(inline="always")
def _scaled(x: float) -> float:
    return 2 * x

@numba.njit(inline="never")
def _called(keys: np.ndarray) -> int:
    return keys[0]

@numba.njit(inline="always")
def _has(keys: np.ndarray, key: int) -> bool:
    return _lookup(keys, key) > _scaled(_first(keys)) + _unannotated(keys, 0) + _called(keys)
"""
    assert sorted(nested_array_helpers(source)) == [
        ("_has", "_first"),
        ("_has", "_lookup"),
        ("_has", "_unannotated"),
    ]
