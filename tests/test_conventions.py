"""Meta-tests of the package's conventions (after python-control's), over every public module.

Public modules: ``fosmc`` and every module below it with no path component
starting with ``_`` (found with :func:`pkgutil.walk_packages`, so a new module
is checked as soon as it exists). Public callables of a module: the functions
and classes named in its ``__all__``; where it has none, those defined in it
whose names do not start with ``_``. Each is checked once, under its qualified
name ``module.qualname`` (a numba dispatcher by its ``py_func``).

The rules:

1. It has a docstring.
2. Every parameter is documented, as an entry of a numpydoc section
   (``name : type``; ``a, b : type``; ``*args``; ``a, ..., z`` covers every
   parameter from ``a`` to ``z`` in the signature's order):

   - a function, every parameter of its signature but ``self``/``cls``, in
     ``Parameters`` or ``Other Parameters``;
   - a class with an ``__init__`` of fosmc's own, that ``__init__``'s
     parameters, in ``Parameters`` or ``Other Parameters`` of the class's
     docstring, of ``__init__``'s, or of the class that defines ``__init__``;
   - a dataclass or NamedTuple, each field that its constructor takes, in
     ``Parameters`` or ``Attributes``, of its own docstring or of the class
     that declares the field (a subclass documents its new fields and may
     refer to its base for the rest: "``delta1, ..., tol``: as for
     :class:`FoFxNTSM`"). Comments next to the fields do not count:
     ``help()`` does not show them;
   - a class whose ``__init__`` comes from outside fosmc (an exception
     subclass, say) has no parameters to document.
3. It says what it returns: a public function, or a public method of a public
   class (its own, classmethods and staticmethods included), whose own body
   returns a value (a ``return`` with a value other than ``None``, not counting
   nested functions and classes) has a numpydoc ``Returns`` or ``Yields``
   section. Generators (context managers, iterators), properties and
   ``__init__`` are not asked for one.
4. No unknown keyword is swallowed: every public callable, and every public
   method of a public class, that takes ``**kwargs`` has an entry in
   :data:`BOGUS_CALLS`, and each of those calls, and a representative set of
   entry points with closed signatures, raises a TypeError naming ``bogus``.

Gaps in files that this test's authors do not own are listed in
:data:`KNOWN_GAPS` (:data:`KNOWN_RETURNS_GAPS` for rule 3), keyed by the file
that must change: each entry must still
fail (a fixed gap fails the test until it leaves the set), and must still name
a checked callable.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import textwrap
from pathlib import Path

import pytest

import fosmc

SRC = Path(fosmc.__file__).resolve().parent

# Known gaps, by owner file (relative to src/fosmc): the qualified names that
# fail a rule above today. Remove an entry when its gap is fixed.
KNOWN_GAPS: dict[str, set[str]] = {}
# The same, for rule 3 (Returns sections) alone.
KNOWN_RETURNS_GAPS: dict[str, set[str]] = {}


def _public_modules() -> list:
    names = ["fosmc"] + [
        m.name
        for m in pkgutil.walk_packages(fosmc.__path__, "fosmc.")
        if not any(p.startswith("_") for p in m.name.split("."))
    ]
    return [importlib.import_module(n) for n in sorted(names)]


def _target(obj):
    return obj.py_func if hasattr(obj, "py_func") else obj  # numba dispatchers


def _qualname(obj) -> str:
    t = _target(obj)
    return f"{t.__module__}.{t.__qualname__}"


def _public_callables() -> dict[str, object]:
    out: dict[str, object] = {}
    for mod in _public_modules():
        names = getattr(mod, "__all__", None)
        if names is None:
            names = [
                n
                for n, o in vars(mod).items()
                if not n.startswith("_") and getattr(o, "__module__", None) == mod.__name__
            ]
        for n in names:
            o = getattr(mod, n)
            t = _target(o)
            if inspect.isfunction(t) or inspect.isclass(t):
                out.setdefault(_qualname(o), o)
    return out


PUBLIC = _public_callables()


def _public_methods() -> dict[str, object]:
    """The public methods of the public classes, by ``module.Class.method``.

    A class's own functions, classmethods and staticmethods whose names do not
    start with ``_``; properties and other attributes are not methods here.
    """
    out: dict[str, object] = {}
    for name, obj in PUBLIC.items():
        t = _target(obj)
        if not inspect.isclass(t):
            continue
        for m, f in vars(t).items():
            f = f.__func__ if isinstance(f, (classmethod, staticmethod)) else f
            if not m.startswith("_") and inspect.isfunction(f):
                out.setdefault(f"{name}.{m}", f)
    return out


METHODS = _public_methods()


def _owner(obj) -> str:
    return Path(inspect.getsourcefile(_target(obj))).resolve().relative_to(SRC).as_posix()


# --- docstrings and their Parameters sections ------------------------------------

_HEADER = re.compile(r"^(\S[^\n]*)\n-{3,}[ \t]*$", re.M)


def _sections(doc: str) -> dict[str, str]:
    """The numpydoc sections of ``doc``: title -> body."""
    heads = list(_HEADER.finditer(doc))
    ends = [h.start() for h in heads[1:]] + [len(doc)]
    return {h.group(1).strip(): doc[h.end() : e] for h, e in zip(heads, ends)}


def _documented(doc: str, titles: tuple[str, ...], order: list[str]) -> set[str]:
    """The names that the entries of the sections ``titles`` of ``doc`` document.

    ``order`` is the signature's order of the parameters, for ``a, ..., z``.
    """
    names: set[str] = set()
    sections = _sections(inspect.cleandoc(doc or ""))
    for title in titles:
        for line in sections.get(title, "").splitlines():
            if not line.strip() or line[0].isspace():
                continue  # an entry's description
            head = line.split(" : ")[0] if " : " in line else line.rstrip(":")
            parts = [p.strip().lstrip("*").strip() for p in head.split(",")]
            for i, p in enumerate(parts):
                if p == "..." and 0 < i < len(parts) - 1:
                    a, z = parts[i - 1], parts[i + 1]
                    if a in order and z in order:
                        names.update(order[order.index(a) : order.index(z) + 1])
                else:
                    names.add(p)
    return names


def _fields(cls) -> list[str] | None:
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls) if f.init]
    if issubclass(cls, tuple) and hasattr(cls, "_fields"):
        return list(cls._fields)
    return None


def _declared_by(cls, field: str):
    for base in cls.__mro__:
        if field in inspect.get_annotations(base):
            return base
    return cls


_PARAMS = ("Parameters", "Other Parameters")


def _undocumented(obj) -> list[str]:
    """The parameters of ``obj`` that its docstrings leave out."""
    t = _target(obj)
    if not inspect.isclass(t):
        order = [p for p in inspect.signature(t).parameters if p not in ("self", "cls")]
        have = _documented(t.__doc__, _PARAMS, order)
        return [p for p in order if p not in have]
    fields = _fields(t)
    if fields is not None:
        own = _documented(t.__doc__, ("Parameters", "Attributes"), fields)
        return [
            f
            for f in fields
            if f not in own
            and f
            not in _documented(_declared_by(t, f).__doc__, ("Parameters", "Attributes"), fields)
        ]
    definer = next((c for c in t.__mro__ if "__init__" in c.__dict__), object)
    if not definer.__module__.startswith("fosmc"):
        return []
    init = definer.__dict__["__init__"]
    order = list(inspect.signature(init).parameters)[1:]
    have = set().union(
        *(_documented(d, _PARAMS, order) for d in (t.__doc__, init.__doc__, definer.__doc__))
    )
    return [p for p in order if p not in have]


def _doc_problems(obj) -> list[str]:
    if not (inspect.getdoc(_target(obj)) or "").strip():
        return ["no docstring"]
    missing = _undocumented(obj)
    return [f"undocumented parameters {missing}"] if missing else []


def _gap(name: str, gaps: dict[str, set[str]]) -> str | None:
    """The owner file of ``name`` if it is a known gap of ``gaps``."""
    return next((f for f, names in gaps.items() if name in names), None)


def _check(name: str, problems: list[str], gaps: str = "KNOWN_GAPS") -> None:
    owner = _gap(name, globals()[gaps])
    if owner is None:
        assert not problems, f"{name}: {'; '.join(problems)}"
    else:
        assert problems, f"{name} now passes: remove it from {gaps}[{owner!r}]"


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_callable_is_documented(name):
    _check(name, _doc_problems(PUBLIC[name]))


# --- Returns sections ------------------------------------------------------------


def _own_nodes(fn: ast.AST):
    """The nodes of a function's own body, not of the functions and classes nested in it."""
    stack = list(fn.body)
    while stack:
        node = stack.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda,
                                 ast.ClassDef)):  # fmt: skip
            stack.extend(ast.iter_child_nodes(node))


def _returns_value(f) -> bool:
    """Whether the function ``f`` returns a value and is not a generator."""
    try:
        source = textwrap.dedent(inspect.getsource(f))
    except (OSError, TypeError):  # no source: nothing to read
        return False
    fn = ast.parse(source).body[0]
    if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
        return False
    nodes = list(_own_nodes(fn))
    if any(isinstance(n, (ast.Yield, ast.YieldFrom)) for n in nodes):
        return False
    return any(
        isinstance(n, ast.Return)
        and n.value is not None
        and not (isinstance(n.value, ast.Constant) and n.value.value is None)
        for n in nodes
    )


RETURNING: dict[str, object] = {
    name: f
    for name, f in sorted(
        {
            **{n: _target(o) for n, o in PUBLIC.items() if not inspect.isclass(_target(o))},
            **METHODS,
        }.items()
    )
    if _returns_value(f)
}

_RETURNS = ("Returns", "Yields")


def _returns_problems(f) -> list[str]:
    sections = _sections(inspect.cleandoc(f.__doc__ or ""))
    return [] if any(s in sections for s in _RETURNS) else ["no Returns section"]


@pytest.mark.parametrize("name", sorted(RETURNING))
def test_returning_callable_says_what_it_returns(name):
    _check(name, _returns_problems(RETURNING[name]), "KNOWN_RETURNS_GAPS")


def test_the_returns_rule_reads_bodies():
    """What counts as returning a value (a change to the reader could empty the rule)."""

    def value(x):
        return x + 1

    def nothing(x):
        if x:
            return None
        return

    def nested(x):
        def inner():
            return x

        inner()

    def generator(x):
        yield x
        return x

    assert [_returns_value(f) for f in (value, nothing, nested, generator)] == [
        True, False, False, False
    ]  # fmt: skip
    assert "fosmc.metrics.rms" in RETURNING and "fosmc.control.base.Controller.lower" in RETURNING
    assert "fosmc.experiments.runs.executors.sigint_blocked" not in RETURNING  # a context manager


# --- unknown keywords ----------------------------------------------------------


def _takes_kwargs(f) -> bool:
    try:
        params = inspect.signature(f).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.kind is p.VAR_KEYWORD for p in params)


def _kwargs_callables() -> list[str]:
    """Public callables and public methods of public classes that take ``**kwargs``."""
    out = []
    for name, obj in PUBLIC.items():
        t = _target(obj)
        if not inspect.isclass(t):
            out += [name] if _takes_kwargs(t) else []
            continue
        out += [name] if _fields(t) is None and _takes_kwargs(t) else []
        for klass in t.__mro__:
            if not klass.__module__.startswith("fosmc"):
                continue
            for m, f in vars(klass).items():
                if not m.startswith("_") and inspect.isfunction(f) and _takes_kwargs(f):
                    out.append(f"{klass.__module__}.{klass.__qualname__}.{m}")
    return sorted(set(out))


def _smc_gains():
    from fosmc.control.smc import SMCGains

    return SMCGains


# Every callable that takes **kwargs, called with an unknown keyword.
BOGUS_CALLS = {
    "fosmc.control.base.Controller.replace": lambda: fosmc.control.SMC().replace(bogus=1),
    "fosmc.control.base.Controller.gain_tuple": lambda: fosmc.control.SMC().gain_tuple(
        _smc_gains(), bogus=1
    ),
    "fosmc.scenarios.Scenario.replace": lambda: fosmc.scenarios.paper_case(1).replace(bogus=1),
}

# Entry points with closed signatures: Python itself rejects the keyword.
CLOSED_CALLS = {
    "fosmc.fractional.derivative.derivative": lambda: fosmc.fractional.derivative(
        [1.0, 2.0], 0.1, 0.5, bogus=1
    ),
    "fosmc.fractional.streaming.StreamingOperator": lambda: fosmc.fractional.StreamingOperator(
        0.5, 0.1, bogus=1
    ),
    "fosmc.simulation.simulate": lambda: fosmc.simulate(None, None, None, bogus=1),
    "fosmc.control.fofxntsm.FoFxNTSM": lambda: fosmc.control.FoFxNTSM(bogus=1),
    "fosmc.scenarios.joint_sinusoid": lambda: fosmc.scenarios.joint_sinusoid(3, bogus=1),
    "fosmc.metrics.summary": lambda: fosmc.metrics.summary(None, bogus=1),
    "fosmc.robots.puma560_corke.puma560_corke": lambda: fosmc.robots.puma560_corke(bogus=1),
    "fosmc.theory.settling_time_bound": lambda: fosmc.theory.settling_time_bound(None, bogus=1),
}


def test_every_kwargs_callable_has_a_bogus_call():
    missing = [n for n in _kwargs_callables() if n not in BOGUS_CALLS]
    assert not missing, f"add a call with bogus=1 to BOGUS_CALLS for {missing}"
    stale = [n for n in BOGUS_CALLS if n not in _kwargs_callables()]
    assert not stale, f"no longer take **kwargs (move to CLOSED_CALLS or remove): {stale}"


def _kwargs_problems(call) -> list[str]:
    try:
        call()
    except TypeError as e:
        return [] if "bogus" in str(e) else [f"TypeError not naming 'bogus': {e}"]
    except Exception as e:  # the keyword got past the signature
        return [f"accepted bogus=1, then raised {type(e).__name__}: {e}"]
    return ["accepted bogus=1 silently"]


@pytest.mark.parametrize("name", sorted(BOGUS_CALLS | CLOSED_CALLS))
def test_unknown_keyword_is_rejected(name):
    _check(name, _kwargs_problems((BOGUS_CALLS | CLOSED_CALLS)[name]))


# --- the gaps themselves ---------------------------------------------------------


def test_known_gaps_name_checked_callables():
    checked = set(PUBLIC) | set(BOGUS_CALLS) | set(CLOSED_CALLS)
    stale = {f: sorted(n - checked) for f, n in KNOWN_GAPS.items() if n - checked}
    assert not stale, f"KNOWN_GAPS entries that name nothing checked (moved? remove): {stale}"
    stale = {f: sorted(n - set(RETURNING)) for f, n in KNOWN_RETURNS_GAPS.items()
             if n - set(RETURNING)}  # fmt: skip
    assert not stale, f"KNOWN_RETURNS_GAPS entries that name nothing checked: {stale}"


def test_known_gaps_are_keyed_by_their_file():
    owned = {**RETURNING, **PUBLIC}
    wrong = {
        n: (f, _owner(owned[n]))
        for gaps in (KNOWN_GAPS, KNOWN_RETURNS_GAPS)
        for f, names in gaps.items()
        for n in names
        if n in owned and _owner(owned[n]) != f
    }
    assert not wrong, f"known gaps under the wrong file (name: (key, file)): {wrong}"


def test_the_rules_see_the_package():
    """The walk finds the modules and callables (an import change could empty it)."""
    modules = {m.__name__ for m in _public_modules()}
    assert {"fosmc.fractional", "fosmc.control", "fosmc.experiments.sweep.study"} <= modules
    assert "fosmc.fractional._kernels" not in modules
    assert "fosmc.fractional.derivative.derivative" in PUBLIC
    assert "fosmc.control.fofxntsm.FxNTSM" in PUBLIC


def test_every_public_module_is_in_the_api_reference():
    """Each public module has a ``::: module`` block on a page of docs/api (the API reference)."""
    api = SRC.parents[1] / "docs" / "api"
    text = "\n".join(p.read_text(encoding="utf-8") for p in sorted(api.glob("*.md")))
    shown = set(re.findall(r"^::: (fosmc[\w.]*)\s*$", text, re.M))
    modules = {m.__name__ for m in _public_modules()}
    missing, stale = sorted(modules - shown), sorted(shown - modules)
    assert not missing, f"add to a page of docs/api (::: module): {missing}"
    assert not stale, f"docs/api shows modules that are not public modules: {stale}"


def test_version():
    assert fosmc.__version__.count(".") == 2
