"""Nothing a user reads carries the project's internal words, and every path it names exists.

What a user reads: the docs (docs/**/*.md), the notebooks (markdown and code cells),
README.md, benchmarks/README.md, every ``shipcrane`` subcommand's ``--help``, the
messages of ``UserInputError`` (and its subclasses) and the string literals from which
the report (shipcrane_drake/report/) is written. None of it may say "issue 14",
"session", "so far" or point into ``../shared`` (a folder outside the repository): it
cites the thesis, a doc in the repository or a command instead.

Every relative link and every repository path named in backticks in docs/**/*.md and
the notebooks resolves to a file or folder inside the repository.
"""

import argparse
import ast
import glob
import json
import re
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "shipcrane_drake"

# The patterns of the internal words. A space may be any run of whitespace, so a word
# pair wrapped across two lines of a paragraph is still found.
INTERNAL_WORDS = {
    "issue N": re.compile(r"\bissues?\s?#?\d+", re.IGNORECASE),
    "session": re.compile(r"\bsessions?\b", re.IGNORECASE),
    "so far": re.compile(r"\bso\s+far\b", re.IGNORECASE),
    "../shared": re.compile(r"\.\./shared"),
}


# Names of files the tool writes, which a user opens by that name: not internal words.
FILE_NAMES = re.compile(r"\bsessions\.json\b")


def _offences(label: str, text: str, first_line: int = 1) -> list[str]:
    """``label:line: text`` for each match of an internal word in ``text``."""
    found = []
    searched = FILE_NAMES.sub(lambda m: "#" * len(m.group()), text)
    for name, pattern in INTERNAL_WORDS.items():
        for match in pattern.finditer(searched):
            line = first_line + text.count("\n", 0, match.start())
            found.append(f"{label}:{line}: [{name}] {text.splitlines()[line - first_line].strip()[:160]}")
    return found


def _report(offences: list[str]) -> str:
    return f"{len(offences)} internal word(s):\n" + "\n".join(offences[:40])


# --------------------------------------------------------------------------- the texts

def _markdown_files() -> list[Path]:
    paths = [Path(p) for p in glob.glob(str(ROOT / "docs" / "**" / "*.md"), recursive=True)]
    return sorted(p for p in paths if "images" not in p.relative_to(ROOT / "docs").parts)


def _notebooks() -> list[Path]:
    return sorted((ROOT / "notebooks").glob("*.ipynb"))


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def _cells(path: Path, outputs: bool = True):
    """(label, text) of each markdown and code cell, and (``outputs``) of each text a code cell's stored
    outputs show (a reader on a code host sees them without running anything)."""
    notebook = json.loads(path.read_text(encoding="utf-8"))
    for index, cell in enumerate(notebook["cells"]):
        if cell["cell_type"] in ("markdown", "code"):
            yield f"{path.relative_to(ROOT)}[cell {index}]", _text(cell["source"])
        for number, output in enumerate(cell.get("outputs", []) if outputs else []):
            data = output.get("data", {})
            for kind in ("text/markdown", "text/plain", "text/html"):
                if kind in data:
                    yield f"{path.relative_to(ROOT)}[cell {index} output {number}]", _text(data[kind])
            if "text" in output:
                yield f"{path.relative_to(ROOT)}[cell {index} output {number}]", _text(output["text"])


def _subparsers(parser: argparse.ArgumentParser, prog: str = "shipcrane"):
    """(prog, parser) of the parser and of every subcommand under it, recursively."""
    yield prog, parser
    for action in parser._actions:  # argparse keeps its subcommands only here
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _subparsers(sub, f"{prog} {name}")


def _help_texts(monkeypatch) -> list[tuple[str, str]]:
    monkeypatch.setenv("COLUMNS", "2000")  # no wrapping, so a phrase is never split across lines
    from shipcrane_drake.cli.main import build_parser

    seen, texts = set(), []
    for prog, parser in _subparsers(build_parser()):
        if id(parser) not in seen:  # an alias shares its parser
            seen.add(id(parser))
            texts.append((f"`{prog} --help`", parser.format_help()))
    return texts


@lru_cache(maxsize=None)
def _tree(path: Path) -> ast.Module:
    """The parsed module (parsed once for every test of this file)."""
    return ast.parse(path.read_text(encoding="utf-8"))


def _python_files(folder: Path, exclude=()) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if not any(part in exclude for part in p.relative_to(folder).parts))


def _strings(node: ast.AST):
    """Every string constant under ``node`` (f-string parts included), with its line."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            yield sub.lineno, sub.value


def _docstring_nodes(tree: ast.AST) -> set[int]:
    """id() of the docstring constants: a docstring is for the programmer, not the user."""
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                ids.add(id(body[0].value))
    return ids


def _user_input_error_names(files: list[Path]) -> set[str]:
    """UserInputError and every class in the package that derives from it (transitively)."""
    bases: dict[str, set[str]] = {}
    for path in files:
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.ClassDef):
                bases.setdefault(node.name, set()).update(
                    b.id if isinstance(b, ast.Name) else b.attr for b in node.bases if isinstance(b, (ast.Name, ast.Attribute)))
    names = {"UserInputError"}
    while True:
        more = {name for name, parents in bases.items() if parents & names} - names
        if not more:
            return names
        names |= more


def _error_messages() -> list[tuple[str, str, int]]:
    """(label, literal, line) of each string literal passed to a UserInputError or a subclass."""
    files = _python_files(PACKAGE)
    errors = _user_input_error_names(files)
    found = []
    for path in files:
        tree = _tree(path)
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                name = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", None)
                if name in errors:
                    for argument in [*node.args, *(k.value for k in node.keywords)]:
                        for line, text in _strings(argument):
                            found.append((str(path.relative_to(ROOT)), text, line))
    return found


def _report_literals() -> list[tuple[str, str, int]]:
    """(label, literal, line) of each non-docstring string literal in shipcrane_drake/report/*.py."""
    found = []
    for path in sorted((PACKAGE / "report").glob("*.py")):
        tree = _tree(path)
        docstrings = _docstring_nodes(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                found.append((str(path.relative_to(ROOT)), node.value, node.lineno))
    return found


def _literal_offences(literals) -> list[str]:
    offences = []
    for label, text, line in literals:
        offences += _offences(label, text, line)
    return offences


# --------------------------------------------------------------------------- the tests

def test_the_patterns_find_what_they_are_for():
    """The grep itself can fail: each pattern catches its word, wrapped or not, and spares look-alikes."""
    text = "(issue 14)\nissue 15's rows\nIssues #3\nthe session\nso\nfar\n../shared/design\n"
    assert len(_offences("x", text)) == 6
    assert [o.split(":")[1] for o in _offences("x", text)][:3] == ["1", "2", "3"]
    assert _offences("x", "a tissue 3, the issued 4 tables, sofar, possession, ./shared, `sessions.json`") == []
    assert len(_offences("x", "one session of sessions.json")) == 1


def test_docs_carry_no_internal_words():
    offences = []
    for path in _markdown_files():
        offences += _offences(str(path.relative_to(ROOT)), path.read_text(encoding="utf-8"))
    assert _markdown_files(), "no docs found"
    assert not offences, _report(offences)


def test_notebooks_carry_no_internal_words():
    offences = []
    for path in _notebooks():
        for label, source in _cells(path):
            offences += _offences(label, source)
    assert _notebooks(), "no notebooks found"
    assert not offences, _report(offences)


@pytest.mark.parametrize("name", ["README.md", "benchmarks/README.md"])
def test_readmes_carry_no_internal_words(name):
    offences = _offences(name, (ROOT / name).read_text(encoding="utf-8"))
    assert not offences, _report(offences)


def test_help_of_every_subcommand_carries_no_internal_words(monkeypatch):
    texts = _help_texts(monkeypatch)
    assert len(texts) > 10 and any(prog.startswith("`shipcrane gains ") for prog, _ in texts), \
        "the walk did not reach the subcommands"
    offences = []
    for label, text in texts:
        offences += _offences(label, text)
    assert not offences, _report(offences)


def test_error_messages_carry_no_internal_words():
    literals = _error_messages()
    assert len(literals) > 20, "the walk found no error messages"
    offences = _literal_offences(literals)
    assert not offences, _report(offences)


def test_printed_text_outside_the_report_carries_no_internal_words():
    """What the commands print and write besides --help and errors (progress lines, run tables,
    calibration.md): every non-docstring literal of the package outside shipcrane_drake/report/."""
    literals = []
    for path in _python_files(PACKAGE, exclude=("report",)):
        tree = _tree(path)
        docstrings = _docstring_nodes(tree)
        literals += [(str(path.relative_to(ROOT)), node.value, node.lineno) for node in ast.walk(tree)
                     if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings]
    assert len(literals) > 500, "the walk found no text"
    offences = _literal_offences(literals)
    assert not offences, _report(offences)


def test_report_text_carries_no_internal_words():
    """The report is written from the literals of shipcrane_drake/report/ (docstrings excepted)."""
    literals = _report_literals()
    assert len(literals) > 100, "the walk found no report text"
    offences = _literal_offences(literals)
    assert not offences, _report(offences)


# --------------------------------------------------------------------------- paths a user follows

_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)")
_TICKED = re.compile(r"`([^`\s]+)`")
_PLACEHOLDER = re.compile(r"[<>{}]|\b[A-Z][A-Z0-9_-]*[A-Z0-9]\b")  # docs/sweeps/<name>/, DIR/, out/NAME


def _is_external(target: str) -> bool:
    return bool(re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", target)) or target.startswith("#")


def _inside_repository(path: Path) -> bool:
    try:
        path.resolve().relative_to(ROOT)
    except ValueError:
        return False
    return True


def _exists(candidate: Path) -> bool:
    if any(ch in str(candidate) for ch in "*?["):
        return any(_inside_repository(Path(p)) for p in glob.glob(str(candidate)))
    return candidate.exists() and _inside_repository(candidate)


def _named_roots() -> set[str]:
    """The first parts a path in backticks starts with when it means a file of this repository."""
    names = {p.name for p in ROOT.iterdir() if not p.name.startswith(".")}
    names |= {p.name for p in PACKAGE.iterdir() if p.is_dir() and not p.name.startswith("__")}
    return names - {"out"}


def _texts_with_paths():
    for path in _markdown_files():
        yield str(path.relative_to(ROOT)), path.parent, path.read_text(encoding="utf-8")
    for path in _notebooks():  # the cells' own text: a stored output's links are relative to the folder it wrote
        for label, source in _cells(path, outputs=False):
            yield label, path.parent, source


def _broken_paths() -> list[str]:
    roots = _named_roots()
    broken = []
    for label, folder, text in _texts_with_paths():
        for match in _LINK.finditer(text):
            target = match.group(1).split("#")[0]
            if target and not _is_external(match.group(1)) and not _exists(folder / target):
                broken.append(f"{label}: link ({match.group(1)})")
        for match in _TICKED.finditer(text):
            named = match.group(1).rstrip(".,;:")
            if "/" not in named or _is_external(named) or "(" in named or "=" in named or _PLACEHOLDER.search(named):
                continue
            if named.startswith("../") or named.split("/")[0] in roots:
                places = (ROOT / named, folder / named, PACKAGE / named)
                if not any(_exists(place) for place in places):
                    broken.append(f"{label}: path `{named}`")
    return broken


def test_path_check_can_fail(tmp_path):
    assert not _exists(ROOT / ".." / "shared" / "design" / "model-based.md"), "a path outside the repository"
    assert _exists(PACKAGE / "data" / "scenarios" / "heavy-payload.yaml")
    assert _exists(PACKAGE / "data" / "scenarios" / "*.yaml")
    assert not _exists(PACKAGE / "data" / "scenarios" / "no-such-file.yaml")


def test_every_link_and_repository_path_in_the_docs_and_notebooks_resolves():
    broken = _broken_paths()
    assert not broken, f"{len(broken)} path(s) that do not resolve inside the repository:\n" + "\n".join(broken)


def test_scenario_files_are_named_where_they_are():
    """The scenario YAMLs live in shipcrane_drake/data/scenarios/; shipcrane_drake/scenarios/ is Python code."""
    assert sorted((PACKAGE / "data" / "scenarios").glob("*.yaml"))
    assert not sorted((PACKAGE / "scenarios").glob("*.yaml"))
    wrong = re.compile(r"scenario (?:YAML |file |files )?(?:\w+ )?in `shipcrane_drake/scenarios/`", re.IGNORECASE)
    offences = [label for label, _, text in _texts_with_paths() if wrong.search(text)]
    assert not offences, offences
