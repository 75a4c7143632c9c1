"""The package's surface: every name is documented and has a type stub,
and the stubs ship with the package (py.typed)."""

import ast
import inspect
from importlib import resources

import rendeq
import rendeq._rendeq as ext


def stub_names() -> dict:
    text = (resources.files("rendeq") / "_rendeq.pyi").read_text()
    names = {}
    for node in ast.parse(text).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} \
                if isinstance(node, ast.ClassDef) else set()
            names[node.name] = members
    return names


def public(obj) -> list:
    return [n for n in dir(obj) if not n.startswith("_")]


def test_every_name_has_a_docstring_and_a_stub():
    stubs = stub_names()
    assert (resources.files("rendeq") / "py.typed").is_file()
    for name in rendeq.__all__:
        if name == "__version__":
            continue
        obj = getattr(rendeq, name)
        assert inspect.getdoc(obj), f"{name} has no docstring"
        assert name in stubs, f"{name} has no stub"
        if inspect.isclass(obj) and obj is not rendeq.Error:
            for member in public(obj):
                assert inspect.getdoc(getattr(obj, member)), f"{name}.{member} has no docstring"
                assert member in stubs[name], f"{name}.{member} has no stub"
    assert set(public(ext)) - {"PathLike", "Image"} <= set(rendeq.__all__)
    assert rendeq.__version__
