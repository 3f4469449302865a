"""Every public function, method and class of ``design/`` and ``plants/`` has numpydoc sections.

Read from the source with :mod:`ast` (nothing is imported), like python-control's docstring
test. The rules:

- every public top-level function, public class and public method of a public class has a
  docstring (public: the name does not start with ``_``, so dunder methods are skipped);
  a property needs only its one-line docstring;
- a function or method with parameters other than ``self``/``cls`` has a ``Parameters``
  section that names each of them and nothing else (``*args``/``**kwargs`` with or without
  the stars; grouped names such as ``a, b : float`` count for each name);
- a function annotated to return something other than ``None`` has a ``Returns`` (or
  ``Yields``) section;
- a function that ``raise``\\ s an exception directly in its body has a ``Raises`` section
  naming each exception class it raises there (a bare ``raise`` re-raise does not count);
- a public class with fields (dataclass/NamedTuple annotations) or ``__init__`` parameters has
  a ``Parameters`` or ``Attributes`` section naming each of them (``__init__`` parameters may
  instead be in ``__init__``'s own ``Parameters``).

Sections use the numpydoc underline format: a title line, then a line of as many ``-``.
The section parser is small and local (numpydoc itself pulls in Sphinx).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("design", "plants")

# Files that other helpers are editing concurrently (issue 18); the lead adds their sections
# after merging, then empties this set. Paths relative to the repository root.
PENDING = {
    "design/freqresp.py",
    "design/margins.py",
    "design/timeresponse.py",
    "design/locus.py",
    "design/lti.py",
    "design/stiffness.py",
    "plants/params.py",
    "plants/units.py",
    "plants/registry.py",
}

SECTIONS = ("Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Raises",
            "Warns", "Warnings", "See Also", "Notes", "References", "Examples", "Attributes",
            "Methods")
PROPERTY_DECORATORS = {"property", "cached_property", "setter", "getter", "deleter"}


def parse_sections(doc: str) -> dict[str, list[str]]:
    """Split a cleaned docstring into ``{section title: body lines}`` (numpydoc underlines)."""
    lines = doc.splitlines()
    sections: dict[str, list[str]] = {}
    current = None
    i = 0
    while i < len(lines):
        title = lines[i].strip()
        underline = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if title in SECTIONS and underline == "-" * len(title) and lines[i] == title:
            current = title
            sections[current] = []
            i += 2
            continue
        if current is not None:
            sections[current].append(lines[i])
        i += 1
    return sections


def entry_names(body: list[str]) -> list[str]:
    """Names of the entries of a Parameters-like section: unindented ``name : type`` lines."""
    names = []
    for line in body:
        if not line.strip() or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0] if " : " in line else line
        names.extend(part.strip().lstrip("*") for part in head.split(","))
    return [name for name in names if name]


def _decorator_names(node) -> set[str]:
    names = set()
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if isinstance(target, ast.Attribute):
            names.add(target.attr)
        elif isinstance(target, ast.Name):
            names.add(target.id)
    return names


def _parameters(node, method: bool) -> list[str]:
    args = node.args
    positional = [a.arg for a in (*args.posonlyargs, *args.args)]
    if method and "staticmethod" not in _decorator_names(node) and positional:
        positional = positional[1:]
    names = positional + [a.arg for a in args.kwonlyargs]
    if args.vararg:
        names.append(args.vararg.arg)
    if args.kwarg:
        names.append(args.kwarg.arg)
    return names


def _own_nodes(node):
    """Nodes of a function body, not descending into nested functions, lambdas or classes."""
    stack = list(node.body)
    while stack:
        child = stack.pop()
        yield child
        for grandchild in ast.iter_child_nodes(child):
            if not isinstance(grandchild, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda,
                                           ast.ClassDef)):
                stack.append(grandchild)


def _raised(node) -> list[str]:
    """Exception class names raised directly in the body (``?`` for ``raise variable``)."""
    found = []
    for child in _own_nodes(node):
        if isinstance(child, ast.Raise) and child.exc is not None:
            exc = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
            if isinstance(exc, ast.Attribute):
                found.append(exc.attr)
            elif isinstance(exc, ast.Name) and exc.id[:1].isupper():
                found.append(exc.id)
            else:
                found.append("?")
    return found


def _returns_value(node) -> bool:
    ann = node.returns
    if ann is None:
        return False
    return not (isinstance(ann, ast.Constant) and ann.value in (None, "None"))


def check_function(node, where: str, method: bool) -> list[str]:
    """Problems with one function's or method's docstring."""
    doc = ast.get_docstring(node)
    if not doc:
        return [f"{where}: no docstring"]
    if PROPERTY_DECORATORS & _decorator_names(node):
        return []
    problems = []
    sections = parse_sections(doc)
    params = _parameters(node, method)
    if params:
        if "Parameters" not in sections:
            problems.append(f"{where}: no Parameters section for {params}")
        else:
            documented = entry_names(sections["Parameters"])
            documented += entry_names(sections.get("Other Parameters", []))
            missing = [p for p in params if p not in documented]
            extra = [d for d in documented if d not in params]
            if missing:
                problems.append(f"{where}: Parameters does not name {missing}")
            if extra:
                problems.append(f"{where}: Parameters names {extra}, not in the signature")
    if _returns_value(node) and not (sections.get("Returns") or sections.get("Yields")):
        problems.append(f"{where}: no Returns section")
    raised = _raised(node)
    if raised:
        if "Raises" not in sections:
            problems.append(f"{where}: raises {sorted(set(raised))} but has no Raises section")
        else:
            named = entry_names(sections["Raises"])
            missing = sorted({r for r in raised if r != "?" and r not in named})
            if missing:
                problems.append(f"{where}: Raises does not name {missing}")
    return problems


def _fields(node: ast.ClassDef) -> list[str]:
    """Public annotated class-level names (dataclass / NamedTuple fields), ClassVar excluded."""
    names = []
    for stmt in node.body:
        if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
            if "ClassVar" in ast.unparse(stmt.annotation) or stmt.target.id.startswith("_"):
                continue
            names.append(stmt.target.id)
    return names


def check_class(node: ast.ClassDef, where: str) -> list[str]:
    """Problems with one class's docstring and its public methods'."""
    doc = ast.get_docstring(node)
    problems = [] if doc else [f"{where}: no docstring"]
    sections = parse_sections(doc or "")
    described = entry_names(sections.get("Parameters", []))
    described += entry_names(sections.get("Attributes", []))
    wanted = _fields(node)
    for stmt in node.body:
        if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)) and stmt.name == "__init__":
            init_doc = parse_sections(ast.get_docstring(stmt) or "")
            init_described = entry_names(init_doc.get("Parameters", []))
            wanted += [p for p in _parameters(stmt, method=True) if p not in init_described]
    if doc and wanted:
        if not ({"Parameters", "Attributes"} & sections.keys()):
            problems.append(f"{where}: no Parameters or Attributes section for {wanted}")
        else:
            missing = [w for w in dict.fromkeys(wanted) if w not in described]
            if missing:
                problems.append(f"{where}: fields not described: {missing}")
    for stmt in node.body:
        if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)) and stmt.name[0] != "_":
            problems += check_function(stmt, f"{where}.{stmt.name}", method=True)
    return problems


def check_source(source: str, name: str) -> list[str]:
    """Every docstring problem in one module's source."""
    tree = ast.parse(source, filename=name)
    problems = []
    for node in tree.body:
        if getattr(node, "name", "_").startswith("_"):
            continue
        where = f"{name}:{node.lineno} {node.name}" if hasattr(node, "name") else name
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            problems += check_function(node, where, method=False)
        elif isinstance(node, ast.ClassDef):
            problems += check_class(node, where)
    return problems


def _modules() -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for folder in FOLDERS
                  for p in (ROOT / folder).rglob("*.py"))


@pytest.mark.parametrize("module", [m for m in _modules() if m not in PENDING])
def test_public_api_has_numpydoc_sections(module):
    problems = check_source((ROOT / module).read_text(), module)
    assert not problems, "\n".join(problems)


def test_pending_list_names_existing_files():
    assert PENDING <= set(_modules()), PENDING - set(_modules())


GOOD = '''
from dataclasses import dataclass

@dataclass
class Box:
    """A box.

    Attributes
    ----------
    width_m, height_m : float
        Sides, m.
    """

    width_m: float
    height_m: float

    @property
    def area(self) -> float:
        """Area, m^2."""
        return self.width_m * self.height_m

    def scaled(self, factor: float, *args, **kwargs) -> "Box":
        """Scaled copy.

        Parameters
        ----------
        factor : float
            Scale, dimensionless.
        *args, **kwargs
            Ignored.

        Returns
        -------
        Box
            The scaled box.

        Raises
        ------
        ValueError
            If ``factor <= 0``.
        """
        if factor <= 0:
            raise ValueError("factor")
        return Box(factor * self.width_m, factor * self.height_m)

def _private(x):
    return x
'''


def test_checker_accepts_a_complete_module():
    assert check_source(GOOD, "good") == []


@pytest.mark.parametrize("edit, complaint", [
    (lambda s: s.replace("    width_m, height_m : float\n", "    width_m : float\n"),
     "fields not described: ['height_m']"),
    (lambda s: s.replace("        factor : float\n", "        scale : float\n"),
     "Parameters does not name ['factor']"),
    (lambda s: s.replace("        *args, **kwargs\n", "        *args\n"),
     "Parameters does not name ['kwargs']"),
    (lambda s: s.replace("        Returns\n        -------\n", "        Returns\n\n"),
     "no Returns section"),
    (lambda s: s.replace("        ValueError\n", "        TypeError\n"),
     "Raises does not name ['ValueError']"),
    (lambda s: s.replace('"""Area, m^2."""', "pass"), "area: no docstring"),
    (lambda s: s.replace("        Parameters\n        ----------\n",
                         "        Parameters\n        ---\n"),
     "no Parameters section"),
])
def test_checker_finds_each_kind_of_gap(edit, complaint):
    bad = edit(GOOD)
    assert bad != GOOD
    problems = check_source(bad, "bad")
    assert any(complaint in p for p in problems), problems
