"""The type stubs (python/bbn/_bbn.pyi) against the module itself: every public function and class
of bbn._bbn is in the stubs with the same parameter names, in the same order, and has a docstring;
the stubs name nothing the module lacks. Editors complete from the stubs, so a stub that drifts from
the module misleads them."""
import ast
import inspect
import pathlib
import re

import bbn
import bbn._bbn as ext

STUBS = pathlib.Path(bbn.__file__).with_name("_bbn.pyi")


def stub_tree():
    return ast.parse(STUBS.read_text(), filename=str(STUBS))


def stub_functions(body):
    """name -> [overloads' parameter name lists] for the defs in a module or class body."""
    out = {}
    for node in body:
        if isinstance(node, ast.FunctionDef):
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            out.setdefault(node.name, []).append([n for n in names if n != "self"])
    return out


def runtime_signatures(obj):
    """The parameter name lists of a pybind11 function's overloads, from its docstring's
    signature lines ("name(a: int, *, b: str = 'x') -> T")."""
    doc = obj.__doc__ or ""
    name = obj.__name__
    sigs = []
    for line in doc.splitlines():
        m = re.match(r"^\s*(?:\d+\.\s*)?" + re.escape(name) + r"\((.*)\)\s*->", line)
        if not m:
            continue
        params, depth, cur = [], 0, ""
        for ch in m.group(1):
            if ch in "([{":
                depth += 1
            elif ch in ")]}":
                depth -= 1
            if ch == "," and depth == 0:
                params.append(cur)
                cur = ""
            else:
                cur += ch
        if cur.strip():
            params.append(cur)
        names = []
        for p in params:
            p = p.strip()
            if p in ("*", "/") or not p:
                continue
            names.append(re.split(r"[:=]", p)[0].strip())
        sigs.append([n for n in names if n != "self"])
    return sigs


def described(obj):
    """True when the docstring says more than pybind11's signature lines."""
    name = getattr(obj, "__name__", "")
    lines = [
        l for l in (obj.__doc__ or "").splitlines()
        if l.strip() and not re.match(r"^\s*(?:\d+\.\s*)?" + re.escape(name) + r"\(", l)
        and l.strip() != "Overloaded function."
    ]
    return bool(lines)


def public(obj):
    return {n: getattr(obj, n) for n in dir(obj) if not n.startswith("_")}


def test_every_function_has_a_docstring_and_a_stub_with_its_parameters():
    tree = stub_tree()
    stubs = stub_functions(tree.body)
    funcs = {n: f for n, f in public(ext).items() if callable(f) and not inspect.isclass(f)}
    assert funcs, "the module exports no function"
    for name, f in funcs.items():
        assert described(f), f"{name} has no docstring"
        assert name in stubs, f"{name} is missing from {STUBS.name}"
        for sig in runtime_signatures(f):
            assert sig in stubs[name], f"{name}{tuple(sig)} is not in the stubs: {stubs[name]}"


def test_every_class_and_method_is_in_the_stubs():
    tree = stub_tree()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name, cls in public(ext).items():
        if not inspect.isclass(cls):
            continue
        assert described(cls), f"class {name} has no docstring"
        assert name in classes, f"class {name} is missing from {STUBS.name}"
        body = classes[name].body
        members = stub_functions(body)
        attributes = {t.target.id for t in body if isinstance(t, ast.AnnAssign)}
        for m, v in public(cls).items():
            assert m in members or m in attributes, f"{name}.{m} is missing from {STUBS.name}"
            if isinstance(v, property):
                assert (v.__doc__ or "").strip(), f"{name}.{m} has no docstring"
            elif callable(v):
                assert described(v), f"{name}.{m} has no docstring"


def test_the_stubs_name_nothing_the_module_lacks():
    tree = stub_tree()
    names = set(stub_functions(tree.body)) | {
        n.name for n in tree.body if isinstance(n, ast.ClassDef)
    }
    missing = sorted(n for n in names if not n.startswith("_") and not hasattr(ext, n))
    assert not missing, f"{STUBS.name} names what bbn._bbn does not have: {missing}"
