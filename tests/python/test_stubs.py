"""The .pyi stubs describe the extension module: the same classes, functions and methods, the
same parameter names as the runtime signatures, and py.typed is shipped."""

import ast
import inspect
from pathlib import Path

import pytest

import irb6
from irb6 import _irb6

PKG = Path(irb6.__file__).parent
STUB = ast.parse((PKG / "_irb6.pyi").read_text())


def stub_defs():
    classes, functions = {}, {}
    for node in STUB.body:
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {
                n.name: n for n in node.body if isinstance(n, ast.FunctionDef)
            }
        elif isinstance(node, ast.FunctionDef):
            functions[node.name] = node
    return classes, functions


def params(fn):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n not in ("self", "cls")]


def runtime_params(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [
        p.name
        for p in sig.parameters.values()
        if p.name not in ("self", "cls") and p.kind is not p.VAR_KEYWORD
    ]


def test_py_typed_and_stubs_are_installed():
    assert (PKG / "py.typed").exists()
    assert (PKG / "_irb6.pyi").exists() and (PKG / "sim.pyi").exists()


def test_every_runtime_name_is_stubbed_and_vice_versa():
    classes, functions = stub_defs()
    stubbed = set(classes) | set(functions)
    for node in STUB.body:
        if isinstance(node, ast.AnnAssign):
            stubbed.add(node.target.id)
    runtime = {n for n in dir(_irb6) if not n.startswith("__")} | {"__version__"}
    assert runtime - stubbed == set(), "not in the stubs"
    assert {n for n in stubbed if n not in ("ArrayLike", "F64", "Bool", "FloatOrArray", "BoolOrArray")} - runtime == set()


@pytest.mark.parametrize("name", sorted(stub_defs()[0]))
def test_class_methods_and_parameters_match(name):
    cls = getattr(_irb6, name)
    methods = stub_defs()[0][name]
    if issubclass(cls, BaseException):
        return
    runtime_methods = {
        n
        for n, v in vars(cls).items()
        if not n.startswith("_") and (callable(v) or isinstance(v, (staticmethod, classmethod)))
    }
    stub_methods = {n for n in methods if not n.startswith("_")}
    properties = {
        n for n, f in methods.items() if any(getattr(d, "id", None) == "property" for d in f.decorator_list)
    }
    assert runtime_methods - stub_methods == set()
    for m, fn in methods.items():
        if m in properties:
            assert hasattr(cls, m), m
            continue
        target = cls if m == "__init__" else getattr(cls, m, None)
        assert target is not None, m
        rp = runtime_params(target)
        if rp is not None:
            assert rp == params(fn), f"{name}.{m}: runtime {rp} vs stub {params(fn)}"


@pytest.mark.parametrize("name", sorted(stub_defs()[1]))
def test_function_parameters_match(name):
    rp = runtime_params(getattr(_irb6, name))
    assert rp is None or rp == params(stub_defs()[1][name])
