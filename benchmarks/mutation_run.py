"""A repeatable mutation run over the modules that judge a run or refuse a motion.

Each mutant is one small change to one line of a judging module (a
comparison flipped or its boundary moved, max <-> min, a peak taken as a
mean, an arithmetic operator swapped, a constant moved by one, a returned
truth value negated, a ``not`` removed, a ``raise`` deleted, a refusal
branch never taken, ...). The tests that run that line are run against it;
a mutant that no test fails "survives". The score of a module is the share
of its mutants that some test kills.

The modules (``--module``):

* ``metrics``: shipcrane_drake/studies/metrics.py
* ``findings``: shipcrane_drake/report/findings.py
* ``checks``: shipcrane_drake/scenarios/checks.py and shipcrane_drake/checks/
* ``sweeps``: shipcrane_drake/sweeps/statistics.py and shipcrane_drake/sweeps/paired.py
* ``systems``: the refusal and stop branches of shipcrane_drake/systems/: the
  resolved-rate IK's condition-number refusal and joint-limit stop, every
  check of the runaway monitor, the contact-mode switch (``SYSTEM_SCOPES``)

How it runs:

* Never in the working tree: the repository's tracked and untracked
  (not ignored) files are copied to a new temporary folder, and every
  mutant is written there (``--keep`` leaves the copy). Tests run from the
  copy with the copy first on ``sys.path`` (checked before any mutant).
* On one core, niced: the script pins itself to one CPU (``--cpu``), renices
  itself by 10, runs pytest with ``-n 0 -x -p no:cacheprovider`` and one
  thread per math library.
* Which tests: ``MODULES`` names each module's candidate test files; any
  other tests/test_*.py that imports the module (``keywords``) or is named
  like a file the judging tests are expected in (``TEST_FILE_PATTERNS``)
  joins them. Each candidate file is run once, unmutated, under a line
  tracer that records which lines of the judged files each test executes
  (a module fixture's lines count for every test that uses it). A mutant
  runs only the tests that execute its line, cheapest first, with ``-x``;
  a mutant of a line executed only at import runs every test that touches
  the file. Tests that fail unmutated are left out and reported. The
  per-file records are cached (``--cache-dir``) by the test file's and the
  conftest's contents; a record made against another version of a judged
  file is carried over by a line diff, and a mutant of a line changed since
  runs every test that touches its file (``--fresh`` traces again).
* Speed: one parent process imports the third-party libraries (pydrake,
  numpy, numba, pandas, ...) once and forks a child per mutant, which
  imports the project from the copy and calls ``pytest.main``. A child
  that runs past its timeout (3x the tests' unmutated time + 60 s, see
  ``--timeout-factor``) is killed with its process group and counted as
  killed ("timeout"). The numba kernels (``@njit(cache=True)``) are never
  mutated; a mutant keeps its file's size and modification time (a
  padding comment absorbs the difference) so that numba's cache of the
  unmutated kernels stays valid, and the file's bytecode cache is removed
  so that Python compiles the mutant.

Usage (from the repository root; on demand, not part of CI)::

    .venv/bin/python benchmarks/mutation_run.py                      # every module, every mutant
    .venv/bin/python benchmarks/mutation_run.py --module metrics --module sweeps
    .venv/bin/python benchmarks/mutation_run.py --max-mutants 40     # a deterministic sample per module
    .venv/bin/python benchmarks/mutation_run.py --max-mutants 40 --max-mutants metrics=12
    .venv/bin/python benchmarks/mutation_run.py --list               # the mutants, nothing run
    .venv/bin/python benchmarks/mutation_run.py --rev 90ca5ea        # a commit's files instead of the working tree
    .venv/bin/python benchmarks/mutation_run.py --json out/mutation.json

It prints, per module, the score and each survivor as file:line, the
mutation, and why it was not run when no test executes its line.
"""

from __future__ import annotations

import argparse
import ast
import fnmatch
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# ----------------------------------------------------------------------------
# What is mutated, and the candidate tests of each module.
# ----------------------------------------------------------------------------
MODULES = {
    "metrics": {
        "files": ["shipcrane_drake/studies/metrics.py"],
        "tests": ["test_studies.py", "test_report.py", "test_runaway.py", "test_targets.py"],
        "keywords": ["studies.metrics", "studies import metrics"],
    },
    "findings": {
        "files": ["shipcrane_drake/report/findings.py"],
        "tests": ["test_report.py", "test_model_based.py", "test_gains_record.py", "test_studies.py"],
        "keywords": ["report.findings", "report import findings"],
    },
    "checks": {
        "files": ["shipcrane_drake/scenarios/checks.py", "shipcrane_drake/checks/config_checks.py",
                  "shipcrane_drake/checks/motion.py", "shipcrane_drake/checks/replay.py"],
        "tests": ["test_input_checks.py", "test_scenarios.py", "test_fuzz_scenarios.py", "test_targets.py",
                  "test_faults.py", "test_cli.py", "test_plant_assumptions.py", "test_sea_state.py"],
        "keywords": ["scenarios.checks", "scenarios import checks", "shipcrane_drake.checks"],
        # They pass through validate_config on every build but test other things: with them a survivor
        # of config_checks.py costs ~120 diagram tests (minutes each on one core).
        "exclude": ["test_gains.py", "test_model_based.py", "test_diagram.py"],
    },
    "sweeps": {
        "files": ["shipcrane_drake/sweeps/statistics.py", "shipcrane_drake/sweeps/paired.py"],
        "tests": ["test_sweep_analysis.py", "test_paired.py", "test_sea_state_sweeps.py",
                  "test_model_based_section.py"],
        "keywords": ["sweeps.statistics", "sweeps.paired", "sweeps import statistics", "sweeps import paired"],
    },
    "systems": {
        "files": ["shipcrane_drake/systems/resolved_rate_ik.py", "shipcrane_drake/systems/runaway_monitor.py",
                  "shipcrane_drake/systems/contact_mode.py"],
        "tests": ["test_fast_paths.py", "test_runaway.py", "test_controllers.py", "test_diagram.py",
                  "test_input_checks.py", "test_faults.py"],
        "keywords": ["resolved_rate_ik", "runaway_monitor", "contact_mode", "RunawayMonitor", "ResolvedRateIK"],
    },
}

# Files that tests of judged numbers and refusals are expected in: candidates
# for every module (the tracer decides which lines each one runs).
TEST_FILE_PATTERNS = ["test_judged*.py", "test_refusal*.py", "test_mutation*.py"]

# In systems/, only the refusal and stop branches are mutated: these functions.
SYSTEM_SCOPES = {
    "shipcrane_drake/systems/resolved_rate_ik.py": {
        "ResolvedRateIK._step",  # the joint-limit stop (joint mode) and refusal (Cartesian), the singular raise
        "ResolvedRateIK._condition_below_limit",  # the condition-number refusal (Sec. 2.3.3)
        "ResolvedRateIK.condition_number",
    },
    "shipcrane_drake/systems/runaway_monitor.py": {
        "event_due", "RunawayMonitor.__init__", "RunawayMonitor.stop", "RunawayMonitor._terminate",
        "RunawayMonitor._basic_stop", "RunawayMonitor._tracking_stop", "RunawayMonitor.find_stop",
        "RunawayMonitor._over",
    },
    "shipcrane_drake/systems/contact_mode.py": {"ContactModeSchedule.in_contact", "ContactModeSchedule._calc"},
}

PAD = 256  # bytes of padding comment: a mutant's file keeps the unmutated file's size
PYTEST_ARGS = ["-x", "-q", "-p", "no:cacheprovider", "-n", "0", "-o", "addopts=", "--no-header",
               "-W", "ignore::DeprecationWarning"]
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
               "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")

# ----------------------------------------------------------------------------
# Mutants
# ----------------------------------------------------------------------------
COMPARE_SWAPS = {  # op -> [(replacement, kind)]
    ast.Lt: [("<=", "boundary"), (">=", "negated")],
    ast.LtE: [("<", "boundary"), (">", "negated")],
    ast.Gt: [(">=", "boundary"), ("<=", "negated")],
    ast.GtE: [(">", "boundary"), ("<", "negated")],
    ast.Eq: [("!=", "negated")],
    ast.NotEq: [("==", "negated")],
    ast.In: [("not in", "negated")],
    ast.NotIn: [("in", "negated")],
    ast.Is: [("is not", "negated")],
    ast.IsNot: [("is", "negated")],
}
BINOP_SWAPS = {ast.Add: "-", ast.Sub: "+", ast.Mult: "/", ast.Div: "*", ast.FloorDiv: "/", ast.Mod: "*",
               ast.Pow: "*", ast.BitAnd: "|", ast.BitOr: "&"}
BINOP_TEXT = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//", ast.Mod: "%",
              ast.Pow: "**", ast.BitAnd: "&", ast.BitOr: "|"}
CALL_SWAPS = {"max": ["min"], "min": ["max"], "maximum": ["minimum"], "minimum": ["maximum"],
              "nanmax": ["nanmin", "nanmean"], "nanmin": ["nanmax"], "amax": ["amin", "mean"], "amin": ["amax"],
              "argmax": ["argmin"], "argmin": ["argmax"], "any": ["all"], "all": ["any"], "floor": ["ceil"],
              "ceil": ["floor"], "sum": ["mean"], "mean": ["median"], "median": ["mean"]}
ATTR_EXTRA = {"max": ["mean"]}  # np.max(x) / x.max() -> a mean as well as a min
DROP_CALLS = {"abs", "fabs", "sqrt"}  # f(x) -> x
TRUTH_CALLS = {"any", "all", "bool", "isinstance", "isfinite", "isnan", "array_equal", "allclose", "isclose",
               "startswith", "endswith", "issubset", "exists", "is_file", "is_dir"}


@dataclass
class Mutant:
    module: str
    file: str  # relative to the repository root
    line: int
    end_line: int
    kind: str
    before: str  # the changed text, unmutated
    after: str  # and mutated
    source: str = field(repr=False, default="")  # the whole mutated file (unpadded)
    first_line: int = 0  # its statement's first line (coverage looks at first_line..end_line)

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"

    def describe(self) -> str:
        return f"{self.kind}: `{_short(self.before)}` -> `{_short(self.after)}`"


def _short(text: str, width: int = 90) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 3] + "..."


class _Source:
    """A file's text with (line, col) <-> offset conversion (ast's columns are UTF-8 byte offsets)."""

    def __init__(self, text: str):
        self.text = text
        self.lines = text.splitlines(keepends=True)
        self.starts = [0]
        for line in self.lines:
            self.starts.append(self.starts[-1] + len(line))

    def offset(self, lineno: int, col_bytes: int) -> int:
        line = self.lines[lineno - 1]
        return self.starts[lineno - 1] + len(line.encode("utf-8")[:col_bytes].decode("utf-8", "ignore"))

    def span(self, node) -> tuple[int, int]:
        return self.offset(node.lineno, node.col_offset), self.offset(node.end_lineno, node.end_col_offset)

    def segment(self, node) -> str:
        a, b = self.span(node)
        return self.text[a:b]


def _blank_comments(text: str) -> str:
    """``text`` with each comment replaced by spaces (same length), for finding an operator between operands."""
    out, i = [], 0
    while i < len(text):
        if text[i] == "#":
            j = text.find("\n", i)
            j = len(text) if j < 0 else j
            out.append(" " * (j - i))
            i = j
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def _operator_span(src: _Source, left, right) -> tuple[int, int]:
    """The offsets of the operator between operand nodes ``left`` and ``right`` (parentheses, spaces excluded)."""
    a = src.offset(left.end_lineno, left.end_col_offset)
    b = src.offset(right.lineno, right.col_offset)
    gap = _blank_comments(src.text[a:b])
    strip = " \t\r\n\\()"
    i, j = 0, len(gap)
    while i < j and gap[i] in strip:
        i += 1
    while j > i and gap[j - 1] in strip:
        j -= 1
    return a + i, a + j


def _is_text(node) -> bool:
    return isinstance(node, ast.JoinedStr) or (isinstance(node, ast.Constant) and isinstance(node.value, (str, bytes)))


def _call_name(func) -> str | None:
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return None


def _is_jit(decorator) -> bool:
    node = decorator.func if isinstance(decorator, ast.Call) else decorator
    name = _call_name(node) or ""
    return "jit" in name


class _Collector(ast.NodeVisitor):
    """Walks one module and proposes (kind, start, end, replacement) edits in scope."""

    def __init__(self, src: _Source, scope: set | None):
        self.src = src
        self.scope = scope
        self.qual: list[str] = []
        self.returns: list[str | None] = []  # the enclosing function's return annotation
        self.edits: list[tuple[str, int, int, str, int, int]] = []  # kind, a, b, text, line, end_line
        self.statement = (10 ** 9, 0)  # (first, last) line of the statement being visited

    # -- scope -------------------------------------------------------------
    def _in_scope(self) -> bool:
        if self.scope is None:
            return True
        name = ".".join(self.qual)
        return any(name == s or name.startswith(s + ".") for s in self.scope)

    def _edit(self, kind, a, b, text, node):
        if self._in_scope():
            first, last = self.statement
            self.edits.append((kind, a, b, text, min(first, node.lineno), max(last, node.end_lineno)))

    def visit(self, node):
        # The lines of the statement being visited (of its header, for a compound one): the tracer's
        # line events of an expression fall on its statement's lines, not always on the expression's own.
        if not isinstance(node, ast.stmt):
            return super().visit(node)
        saved = self.statement
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.stmt):
            self.statement = (node.lineno, max(node.lineno, body[0].lineno - 1))
        else:
            self.statement = (node.lineno, node.end_lineno)
        try:
            return super().visit(node)
        finally:
            self.statement = saved

    def visit_ClassDef(self, node):
        for d in node.decorator_list:
            self.visit(d)
        self.qual.append(node.name)
        for stmt in node.body:
            self.visit(stmt)
        self.qual.pop()

    def _function(self, node):
        if any(_is_jit(d) for d in node.decorator_list):
            return  # a compiled kernel: maths, not judging (and numba's cache must stay valid)
        if node.name in ("__repr__", "__str__"):
            return
        for default in node.args.defaults + [d for d in node.args.kw_defaults if d is not None]:
            self.qual.append(node.name)
            self.visit(default)
            self.qual.pop()
        self.qual.append(node.name)
        ann = node.returns
        self.returns.append(ast.unparse(ann) if ann is not None else None)
        body = node.body
        if body and isinstance(body[0], ast.Expr) and _is_text(body[0].value):
            body = body[1:]  # the docstring
        for stmt in body:
            self.visit(stmt)
        self.returns.pop()
        self.qual.pop()

    visit_FunctionDef = visit_AsyncFunctionDef = _function

    # -- nodes that are not mutated inside -----------------------------------
    def visit_JoinedStr(self, node):
        return  # an f-string: text

    def visit_AnnAssign(self, node):
        if node.value is not None:
            self.visit(node.value)
        self.visit(node.target)

    def visit_Expr(self, node):
        if _is_text(node.value):
            return
        self.generic_visit(node)

    def visit_Raise(self, node):
        # Deleting the raise; its message is not mutated.
        a, b = self.src.span(node)
        self._edit("raise deleted", a, b, "pass" + "\n" * (node.end_lineno - node.lineno), node)

    def visit_Assert(self, node):
        return

    # -- mutations -----------------------------------------------------------
    def visit_Compare(self, node):
        operands = [node.left] + node.comparators
        for k, op in enumerate(node.ops):
            a, b = _operator_span(self.src, operands[k], operands[k + 1])
            for text, kind in COMPARE_SWAPS.get(type(op), []):
                self._edit(f"comparison {kind}", a, b, f" {text} ", node)
        self.generic_visit(node)

    def visit_BinOp(self, node):
        if not (_is_text(node.left) or _is_text(node.right)) and type(node.op) in BINOP_SWAPS:
            a, b = _operator_span(self.src, node.left, node.right)
            if self.src.text[a:b] == BINOP_TEXT[type(node.op)]:
                self._edit("arithmetic", a, b, BINOP_SWAPS[type(node.op)], node)
        self.generic_visit(node)

    def visit_AugAssign(self, node):
        if not _is_text(node.value) and type(node.op) in BINOP_SWAPS:
            a, b = _operator_span(self.src, node.target, node.value)
            if self.src.text[a:b] == BINOP_TEXT[type(node.op)] + "=":
                self._edit("arithmetic", a, b, BINOP_SWAPS[type(node.op)] + "=", node)
        self.generic_visit(node)

    def visit_BoolOp(self, node):
        swap = "or" if isinstance(node.op, ast.And) else "and"
        for left, right in zip(node.values, node.values[1:]):
            a, b = _operator_span(self.src, left, right)
            self._edit("and/or swapped", a, b, f" {swap} ", node)
        self.generic_visit(node)

    def visit_UnaryOp(self, node):
        a, b = self.src.span(node)
        oa, _ = self.src.span(node.operand)
        if isinstance(node.op, ast.Not):
            self._edit("`not` removed", a, oa, "", node)
        elif isinstance(node.op, ast.USub):
            self._edit("sign removed", a, oa, "", node)
        self.generic_visit(node)

    def visit_IfExp(self, node):
        if _is_text(node.body) and _is_text(node.orelse):
            return  # a choice of wording
        self.generic_visit(node)

    def visit_If(self, node):
        refusal = any(isinstance(s, (ast.Raise, ast.Return)) for s in node.body)
        if refusal:
            a, b = self.src.span(node.test)
            self._edit("branch never taken", a, b, "False" + "\n" * (node.test.end_lineno - node.test.lineno), node.test)
        self.generic_visit(node)

    def visit_Call(self, node):
        func, name = node.func, _call_name(node.func)
        if isinstance(func, ast.Name):
            swaps = {"max": ["min"], "min": ["max"], "any": ["all"], "all": ["any"]}.get(name, [])  # builtins
        elif isinstance(func, ast.Attribute):
            swaps = CALL_SWAPS.get(name, []) + ATTR_EXTRA.get(name, [])
            numpy = isinstance(func.value, ast.Name) and func.value.id in ("np", "numpy")
            if not numpy:
                swaps = [new for new in swaps if new != "median"]  # x.mean() -> x.median(): no such method on arrays
        else:
            swaps = []
        if swaps:
            # Only the name itself changes (x.max() -> x.min(), np.max -> np.mean).
            end = self.src.offset(func.end_lineno, func.end_col_offset)
            for new in swaps:
                self._edit(f"{name} -> {new}", end - len(name), end, new, node)
        if name in DROP_CALLS and len(node.args) == 1 and not node.keywords:
            a, b = self.src.span(node)
            self._edit(f"{name}() dropped", a, b, "(" + self.src.segment(node.args[0]) + ")", node)
        self.generic_visit(node)

    def visit_Constant(self, node):
        value = node.value
        a, b = self.src.span(node)
        if isinstance(value, bool):
            self._edit("truth constant flipped", a, b, str(not value), node)
        elif isinstance(value, int):
            self._edit("constant + 1", a, b, repr(value + 1), node)
        elif isinstance(value, float):
            if 0 < abs(value) < 1e-6:
                return  # a rounding tolerance (1e-9, 1e-12): doubling it is equivalent by design
            new = 1.0 if value == 0 else value * 2
            self._edit("constant changed", a, b, repr(new), node)

    def visit_Return(self, node):
        value = node.value
        if value is None or (isinstance(value, ast.Constant) and value.value is None):
            return
        annotation = self.returns[-1] if self.returns else None
        truth = (annotation == "bool" or isinstance(value, (ast.Compare, ast.BoolOp))
                 or (isinstance(value, ast.UnaryOp) and isinstance(value.op, ast.Not))
                 or (isinstance(value, ast.Constant) and isinstance(value.value, bool))
                 or (isinstance(value, ast.Call) and _call_name(value.func) in TRUTH_CALLS))
        a, b = self.src.span(value)
        text = self.src.segment(value)
        if truth:
            self._edit("return negated", a, b, f"not ({text})", value)
        elif annotation in ("float", "int"):
            self._edit("return negated", a, b, f"-({text})", value)
        self.generic_visit(node)


def mutants_of(module: str, rel: str, text: str) -> list[Mutant]:
    """Every mutant of file ``rel`` (its text ``text``) in scope, each compiling, in source order."""
    src = _Source(text)
    tree = ast.parse(text)
    collector = _Collector(src, SYSTEM_SCOPES.get(rel))
    collector.visit(tree)
    out, seen = [], set()
    for kind, a, b, new, line, end_line in collector.edits:
        mutated = text[:a] + new + text[b:]
        if mutated == text or mutated in seen:
            continue
        try:
            compiled = ast.parse(mutated)
        except SyntaxError:
            continue
        if ast.dump(compiled) == ast.dump(tree):
            continue
        if mutated.count("\n") != text.count("\n"):
            continue  # line numbers must not move (numba's cache names kernels by line)
        seen.add(mutated)
        at = src.text.count("\n", 0, a)  # the changed line (0-based)
        before_line = src.lines[at].strip()
        after_line = mutated.splitlines()[at].strip()
        # line..end_line: the node's lines, where its bytecode (hence the tracer's line events) may sit.
        out.append(Mutant(module, rel, at + 1, max(end_line, at + 1), kind, before_line, after_line, mutated,
                          first_line=min(line, at + 1)))
    out.sort(key=lambda m: (m.line, m.kind))
    return out


# ----------------------------------------------------------------------------
# The copy
# ----------------------------------------------------------------------------
def copy_rev(source: Path, rev: str, dest: Path) -> int:
    """The files of commit ``rev`` (git archive: nothing in the working tree is read or touched)."""
    import tarfile

    dest.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(["git", "archive", "--format=tar", rev], cwd=source, stdout=subprocess.PIPE)
    n = 0
    with tarfile.open(fileobj=proc.stdout, mode="r|") as tar:
        for member in tar:
            if member.isfile():
                n += 1
            tar.extract(member, dest, filter="data")
    if proc.wait() != 0:
        raise SystemExit(f"git archive {rev} failed")
    return n


def copy_tree(source: Path, dest: Path) -> int:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=source, check=True,
                           capture_output=True).stdout.decode().split("\0")
    n = 0
    for rel in files:
        if not rel or "__pycache__" in rel or rel.endswith((".pyc", ".nbi", ".nbc")):
            continue
        src = source / rel
        if not src.is_file():
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)
        n += 1
    return n


class TargetFile:
    """A judged file in the copy: its unmutated text, padded; writes and restores mutants at the same stat."""

    def __init__(self, tree: Path, rel: str):
        self.path = tree / rel
        if tree not in self.path.resolve().parents:
            raise RuntimeError(f"refusing to write outside the copy: {self.path}")
        self.text = self.path.read_text()
        if not self.text.endswith("\n"):
            self.text += "\n"
        self.size = len(self.text.encode()) + PAD
        self._write(self.text)
        st = self.path.stat()
        self.stamp = (st.st_atime_ns, st.st_mtime_ns)

    def _write(self, text: str) -> None:
        pad = self.size - len(text.encode()) - 2 if hasattr(self, "size") else PAD - 2
        if pad < 0:
            raise ValueError("mutant longer than the padding allows")
        self.path.write_text(text + "#" + " " * pad + "\n")

    def write(self, text: str) -> None:
        self._write(text)
        os.utime(self.path, ns=self.stamp)
        self.drop_bytecode()

    def restore(self) -> None:
        self.write(self.text)

    def drop_bytecode(self) -> None:
        cache = self.path.parent / "__pycache__"
        for pyc in cache.glob(self.path.stem + ".*.pyc"):
            pyc.unlink()


# ----------------------------------------------------------------------------
# Children: one forked process per pytest run
# ----------------------------------------------------------------------------
def run_child(tree: Path, fn, log: Path, timeout_s: float) -> tuple[str, float]:
    """Runs ``fn()`` (returns an exit code) in a forked child with its own process group.

    Returns ("exit:N" | "timeout" | "signal:N", seconds).
    """
    t0 = time.perf_counter()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child
        rc = 3
        try:
            os.setpgid(0, 0)
            fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            os.chdir(tree)
            sys.path.insert(0, str(tree))
            rc = int(fn())
        except BaseException:  # noqa: BLE001 - whatever happens, the child must exit here
            import traceback
            traceback.print_exc()
            rc = 3
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(rc)
    deadline = t0 + timeout_s
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.perf_counter() > deadline:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
            _reap_group(pid)
            return "timeout", time.perf_counter() - t0
        time.sleep(0.05)
    _reap_group(pid)
    if os.WIFSIGNALED(status):
        return f"signal:{os.WTERMSIG(status)}", time.perf_counter() - t0
    return f"exit:{os.WEXITSTATUS(status)}", time.perf_counter() - t0


def _reap_group(pgid: int) -> None:
    """Kills what the child left in its process group (servers, workers)."""
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _pytest_main(args, plugins):
    import pytest

    return pytest.main(args, plugins=plugins)


class _SelectPlugin:
    """Keeps only the chosen tests, cheapest first; records the first failing one."""

    def __init__(self, order: list[str], out: Path):
        self.rank = {nodeid: i for i, nodeid in enumerate(order)}
        self.out = out

    def pytest_collection_modifyitems(self, config, items):
        keep = [item for item in items if item.nodeid in self.rank]
        drop = [item for item in items if item.nodeid not in self.rank]
        keep.sort(key=lambda item: self.rank[item.nodeid])
        items[:] = keep
        if drop:
            config.hook.pytest_deselected(items=drop)

    def pytest_runtest_logreport(self, report):
        if report.failed and not self.out.exists():
            self.out.write_text(report.nodeid)


class _TracePlugin:
    """Records, per test and per fixture, the lines of the judged files executed (module docstring)."""

    def __init__(self, targets: set[str], out: Path):
        self.targets = targets
        self.out = out
        self.stack: list[dict] = []
        self.import_lines: dict = {}
        self.tests: dict = {}  # nodeid -> {"lines", "duration", "outcome", "fixtures"}
        self.fixtures: dict = {}  # key -> {"lines", "cost"}

    # The tracer ---------------------------------------------------------------
    def _global(self, frame, event, arg):
        if frame.f_code.co_filename in self.targets:
            return self._local
        return None

    def _local(self, frame, event, arg):
        if event == "line":
            name, line = frame.f_code.co_filename, frame.f_lineno
            if self.stack:
                for ctx in self.stack:
                    ctx.setdefault(name, set()).add(line)
            else:
                self.import_lines.setdefault(name, set()).add(line)
        return self._local

    def start(self):
        """Traces from now on (before pytest imports the conftest, which imports the package)."""
        import threading

        threading.settrace(self._global)
        sys.settrace(self._global)

    # Contexts -----------------------------------------------------------------
    def _fixture_key(self, fixturedef) -> str:
        return f"{fixturedef.argname}@{fixturedef.baseid}"

    def pytest_runtest_logreport(self, report):
        rec = self.tests.setdefault(report.nodeid, {"lines": {}, "duration": 0.0, "outcome": "passed",
                                                    "fixtures": []})
        rec["duration"] += report.duration
        if report.failed:
            rec["outcome"] = "failed"
        elif report.skipped and rec["outcome"] == "passed":
            rec["outcome"] = "skipped"

    def finish(self, items):
        def plain(d):
            return {name: sorted(lines) for name, lines in d.items()}

        import shipcrane_drake

        data = {
            "package": shipcrane_drake.__file__,
            "import_lines": plain(self.import_lines),
            "fixtures": {k: {"lines": plain(v["lines"]), "cost": v["cost"]} for k, v in self.fixtures.items()},
            "tests": {},
        }
        for nodeid, rec in self.tests.items():
            data["tests"][nodeid] = {"lines": plain(rec["lines"]), "duration": rec["duration"],
                                     "outcome": rec["outcome"], "fixtures": rec["fixtures"]}
        self.out.write_text(json.dumps(data))


def _trace_plugin_class():
    """_TracePlugin with pluggy wrappers (pytest imported only in the child)."""
    import pytest

    class TracePlugin(_TracePlugin):
        @pytest.hookimpl(wrapper=True)
        def pytest_fixture_setup(self, fixturedef, request):
            key = self._fixture_key(fixturedef)
            entry = self.fixtures.setdefault(key, {"lines": {}, "cost": 0.0})
            self.stack.append(entry["lines"])
            t0 = time.perf_counter()
            try:
                return (yield)
            finally:
                entry["cost"] = max(entry["cost"], time.perf_counter() - t0)
                self.stack.pop()

        @pytest.hookimpl(wrapper=True)
        def pytest_runtest_protocol(self, item, nextitem):
            rec = self.tests.setdefault(item.nodeid, {"lines": {}, "duration": 0.0, "outcome": "passed",
                                                      "fixtures": []})
            info = getattr(item, "_fixtureinfo", None)
            keys = []
            if info is not None:
                for name in item.fixturenames:
                    defs = info.name2fixturedefs.get(name)
                    if defs:
                        keys.append(self._fixture_key(defs[-1]))
            rec["fixtures"] = keys
            self.stack.append(rec["lines"])
            try:
                return (yield)
            finally:
                self.stack.pop()

        @pytest.hookimpl(trylast=True)
        def pytest_sessionfinish(self, session):
            sys.settrace(None)
            self.finish(session.items)

    return TracePlugin


# ----------------------------------------------------------------------------
# Coverage records
# ----------------------------------------------------------------------------
def _digest(*paths: Path) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(str(p.name).encode())
        h.update(p.read_bytes() if p.exists() else b"-")
    return h.hexdigest()[:20]


def trace_test_file(tree: Path, test: str, targets: dict, cache_dir: Path, logs: Path, fresh: bool,
                    timeout_s: float) -> dict | None:
    """The per-test line records of tests/``test`` (cached), or None if it could not run.

    ``targets``: {relative path: TargetFile}. The cache is keyed by the test
    file and the conftest; a record made against another version of a judged
    file is carried over by a line diff (``_carry_over``).
    """
    key = _digest(tree / "tests" / test, tree / "tests" / "conftest.py")
    cached = cache_dir / f"{test}.{key}.json"
    if cached.exists() and not fresh:
        data = json.loads(cached.read_text())
        return _carry_over(data, {rel: t.text for rel, t in targets.items()})
    out = logs / f"trace-{test}.json"
    if out.exists():
        out.unlink()
    by_path = {str(tree / rel): rel for rel in targets}

    def child():
        plugin = _trace_plugin_class()(set(by_path), out)
        plugin.start()
        args = [f"tests/{test}"] + [a for a in PYTEST_ARGS if a != "-x"]
        return _pytest_main(args, [plugin])

    status, seconds = run_child(tree, child, logs / f"trace-{test}.log", timeout_s)
    if not out.exists():
        print(f"  {test}: no record ({status}, {seconds:.0f} s; log {logs / f'trace-{test}.log'})")
        return None
    data = json.loads(out.read_text())
    if not data["package"].startswith(str(tree)):
        raise SystemExit(f"the tests imported shipcrane_drake from {data['package']}, not from the copy {tree}")

    def rel(d):
        return {by_path[k]: v for k, v in d.items() if k in by_path}

    data = {
        "status": status, "seconds": seconds,
        "texts": {rel_: t.text for rel_, t in targets.items()},
        "import_lines": rel(data["import_lines"]),
        "fixtures": {k: {"lines": rel(v["lines"]), "cost": v["cost"]} for k, v in data["fixtures"].items()},
        "tests": {n: {**t, "lines": rel(t["lines"])} for n, t in data["tests"].items()},
    }
    cached.write_text(json.dumps(data))
    data["unknown"] = {}
    return data


def _carry_over(data: dict, texts: dict) -> dict:
    """A cached record mapped onto today's judged files: unchanged lines keep their tests (by a line diff).

    Lines that changed or are new, and judged files the record never saw, go
    to ``data["unknown"]``: a mutant there runs every test that touches its
    file.
    """
    import difflib

    data["cached"] = True
    data["unknown"] = {}
    maps = {}
    for rel, text in texts.items():
        old = data.get("texts", {}).get(rel)
        new_lines = text.splitlines()
        if old == text:
            continue
        if old is None:
            data["unknown"][rel] = set(range(1, len(new_lines) + 1))
            continue
        old_lines = old.splitlines()
        mapping = {}
        for block in difflib.SequenceMatcher(None, old_lines, new_lines, autojunk=False).get_matching_blocks():
            for k in range(block.size):
                mapping[block.a + k + 1] = block.b + k + 1
        maps[rel] = mapping
        data["unknown"][rel] = set(range(1, len(new_lines) + 1)) - set(mapping.values())

    def remap(d):
        out = {}
        for rel, lines in d.items():
            if rel in maps:
                out[rel] = sorted(maps[rel][n] for n in lines if n in maps[rel])
            elif rel in texts:
                out[rel] = lines
        return out

    data["import_lines"] = remap(data["import_lines"])
    for fx in data["fixtures"].values():
        fx["lines"] = remap(fx["lines"])
    for t in data["tests"].values():
        t["lines"] = remap(t["lines"])
    return data


class Coverage:
    """Which tests execute which lines, merged over the traced test files."""

    def __init__(self):
        self.tests: dict = {}  # nodeid -> {"file", "cost", "lines": {rel: set}}
        self.failing: list[str] = []
        self.import_lines: dict = {}
        self.unknown: dict = {}  # lines a cached record could not place (changed since)

    def add(self, test_file: str, data: dict) -> None:
        fixtures = data["fixtures"]
        for name, lines in data.get("unknown", {}).items():
            self.unknown.setdefault(name, set()).update(lines)
        for name, lines in data["import_lines"].items():
            self.import_lines.setdefault(name, set()).update(lines)
        for nodeid, rec in data["tests"].items():
            if rec["outcome"] == "failed":
                self.failing.append(nodeid)
                continue
            if rec["outcome"] == "skipped":
                continue
            lines = {name: set(v) for name, v in rec["lines"].items()}
            cost = rec["duration"]
            for key in rec["fixtures"]:
                fx = fixtures.get(key)
                if fx is None:
                    continue
                cost += fx["cost"]
                for name, v in fx["lines"].items():
                    lines.setdefault(name, set()).update(v)
            self.tests[nodeid] = {"file": test_file, "cost": cost, "own": rec["duration"], "lines": lines,
                                  "fixtures": rec["fixtures"]}

    def fixture_costs(self, data_by_file: dict) -> dict:
        return {(f, k): v["cost"] for f, d in data_by_file.items() for k, v in d["fixtures"].items()}

    def covering(self, rel: str, first: int, last: int) -> tuple[list[str], str]:
        """The tests that execute lines first..last of ``rel``, and how they were chosen."""
        span = set(range(first, last + 1))
        hit = [n for n, t in self.tests.items() if t["lines"].get(rel, set()) & span]
        if hit:
            return hit, "line"
        if self.import_lines.get(rel, set()) & span:
            return [n for n, t in self.tests.items() if t["lines"].get(rel)], "import"
        if self.unknown.get(rel, set()) & span:
            return [n for n, t in self.tests.items() if t["lines"].get(rel)], "changed since traced"
        return [], "none"


# ----------------------------------------------------------------------------
# The run
# ----------------------------------------------------------------------------
def candidate_tests(tree: Path, module: str) -> list[str]:
    spec = MODULES[module]
    names = [t for t in spec["tests"] if (tree / "tests" / t).exists()]
    for path in sorted((tree / "tests").glob("test_*.py")):
        if path.name in names or path.name in spec.get("exclude", ()):
            continue
        if any(fnmatch.fnmatch(path.name, p) for p in TEST_FILE_PATTERNS):
            names.append(path.name)
            continue
        text = path.read_text(errors="ignore")
        if any(k in text for k in spec["keywords"]):
            names.append(path.name)
    return names


def warm_imports(tree: Path, tests: list[str], logs: Path, cache_dir: Path) -> int:
    """Imports in this process the third-party modules that collecting ``tests`` imports (never the project).

    The list is learnt once by a child that collects ``tests``, and cached.
    """
    out = cache_dir / "modules.json"

    def child():
        import pytest

        rc = pytest.main([f"tests/{t}" for t in tests] + ["--collect-only", "-q", "-p", "no:cacheprovider",
                                                          "-o", "addopts="])
        import shipcrane_drake

        names = []
        for name, mod in list(sys.modules.items()):
            path = getattr(mod, "__file__", None) or ""
            top = name.split(".")[0]
            if top in ("shipcrane_drake", "conftest", "__main__") or top.startswith("test_") or \
                    path.startswith(str(tree)):
                continue
            names.append(name)
        out.write_text(json.dumps({"modules": names, "package": shipcrane_drake.__file__, "rc": rc}))
        return 0

    if not out.exists():
        status, seconds = run_child(tree, child, logs / "collect.log", 900)
    if not out.exists():
        raise SystemExit(f"collecting the tests failed ({status}); see {logs / 'collect.log'}")
    data = json.loads(out.read_text())
    check = subprocess.run([sys.executable, "-c", "import shipcrane_drake; print(shipcrane_drake.__file__)"],
                           cwd=tree, capture_output=True, text=True, env=os.environ.copy())
    if not check.stdout.strip().startswith(str(tree)):
        raise SystemExit(f"a subprocess imports shipcrane_drake from {check.stdout.strip()!r}, not the copy")
    import importlib
    import warnings

    n = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in data["modules"]:
            if name in sys.modules:
                continue
            try:
                importlib.import_module(name)
                n += 1
            except BaseException:  # noqa: BLE001 - a module that cannot be imported here is simply not warmed
                pass
    return n


def settle_on_one_core(cpu: int | None) -> int:
    cpus = sorted(os.sched_getaffinity(0))
    chosen = cpus[-1] if cpu is None else cpu
    os.sched_setaffinity(0, {chosen})
    try:
        if os.nice(0) < 10:
            os.nice(10 - os.nice(0))
    except OSError:
        pass
    for var in THREAD_VARS:
        os.environ[var] = "1"
    return chosen


def run_mutant(tree: Path, target: TargetFile, mutant: Mutant, tests: list[str], test_files: list[str],
               timeout_s: float, logs: Path, index: int) -> tuple[str, float, str]:
    failed = logs / f"failed-{index}.txt"
    if failed.exists():
        failed.unlink()
    target.write(mutant.source)
    try:
        def child():
            sys.dont_write_bytecode = True  # a mutant's bytecode would carry the unmutated file's stamp
            os.environ["PYTHONDONTWRITEBYTECODE"] = "1"  # in the tests' subprocesses too
            return _pytest_main([f"tests/{f}" for f in test_files] + PYTEST_ARGS, [_SelectPlugin(tests, failed)])

        status, seconds = run_child(tree, child, logs / f"mutant-{index}.log", timeout_s)
    finally:
        target.restore()
    by = failed.read_text() if failed.exists() else ""
    if status == "exit:0":
        return "survived", seconds, ""
    if status == "exit:1":
        return "killed", seconds, by
    if status == "timeout":
        return "timeout", seconds, ""
    if status == "exit:2":
        return "killed", seconds, by or "collection or import failed"
    if status.startswith("signal:"):
        return "killed", seconds, by or status
    return "error", seconds, {"exit:3": "pytest internal error", "exit:4": "pytest usage error",
                              "exit:5": "no test collected"}.get(status, status)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--module", action="append", choices=sorted(MODULES),
                        help="a module group to mutate (repeatable; default every one)")
    parser.add_argument("--max-mutants", action="append", default=[], metavar="[MODULE=]N",
                        help="at most N mutants per module, a deterministic sample (--seed); MODULE=N for one "
                             "module (repeatable, e.g. --max-mutants 40 --max-mutants metrics=12)")
    parser.add_argument("--seed", type=int, default=2005, help="the sample's seed (default 2005)")
    parser.add_argument("--only", action="append", default=[], metavar="FILE:LINE",
                        help="only the mutants of this line (repeatable; FILE as printed, e.g. "
                             "shipcrane_drake/studies/metrics.py:60); applied after --max-mutants")
    parser.add_argument("--list", action="store_true", help="print the mutants and stop")
    parser.add_argument("--source", type=Path, default=REPO, help="the repository to copy (default this one)")
    parser.add_argument("--rev", default=None,
                        help="copy this commit (git archive) instead of the working tree's files")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy")
    parser.add_argument("--cache-dir", type=Path,
                        default=Path(tempfile.gettempdir()) / "shipcrane-mutation-cache",
                        help="where the per-test-file line records are cached")
    parser.add_argument("--fresh", action="store_true", help="trace every test file again (ignore the cache)")
    parser.add_argument("--timeout-factor", type=float, default=3.0,
                        help="a mutant's timeout: this times its tests' unmutated time, + 60 s")
    parser.add_argument("--trace-timeout", type=float, default=1800.0, help="timeout of one test file's trace, s")
    parser.add_argument("--cpu", type=int, default=None, help="the CPU to run on (default the last one)")
    parser.add_argument("--json", type=Path, default=None, help="write every mutant's result here")
    args = parser.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)  # progress lines as they come, also into a file
    modules = args.module or list(MODULES)
    limits = {}
    for item in args.max_mutants:
        name, _, value = item.rpartition("=")
        if name and name not in MODULES:
            parser.error(f"--max-mutants {item}: no module {name!r} (one of {', '.join(MODULES)})")
        limits[name or "*"] = int(value)
    t_start = time.perf_counter()

    source = args.source.resolve()
    work = Path(tempfile.mkdtemp(prefix="shipcrane-mutation-"))
    if source == work or source in work.parents:
        raise SystemExit("the copy must be outside the repository")
    tree, logs = work / "tree", work / "logs"
    logs.mkdir(parents=True)
    try:
        n = copy_rev(source, args.rev, tree) if args.rev else copy_tree(source, tree)
        # Mutants are made from the copy (the same text every mutant starts from).
        targets: dict[str, TargetFile] = {}
        mutants: dict[str, list[Mutant]] = {}
        for module in modules:
            mutants[module] = []
            for rel in MODULES[module]["files"]:
                targets[rel] = TargetFile(tree, rel)
                mutants[module] += mutants_of(module, rel, targets[rel].text)
        chosen: dict[str, list[Mutant]] = {}
        for module in modules:
            pool = mutants[module]
            limit = limits.get(module, limits.get("*"))
            if limit is not None and len(pool) > limit:
                # Ranked by a hash of what the mutant is (not where): an edit elsewhere in the file keeps the
                # sample of the unchanged lines.
                def rank(m):
                    ident = f"{args.seed}|{m.file}|{m.kind}|{m.before}|{m.after}"
                    return hashlib.sha256(ident.encode()).hexdigest()

                keep = set(map(id, sorted(pool, key=rank)[:limit]))
                chosen[module] = [m for m in pool if id(m) in keep]
            else:
                chosen[module] = pool
            if args.only:
                chosen[module] = [m for m in chosen[module] if m.where in args.only]
        if args.list:
            for module in modules:
                print(f"== {module}: {len(chosen[module])} of {len(mutants[module])} mutants")
                for m in chosen[module]:
                    print(f"  {m.where}  {m.describe()}")
            return 0

        cpu = settle_on_one_core(args.cpu)
        os.environ["PYTHONPATH"] = str(tree) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")
        os.environ.pop("PYTHONDONTWRITEBYTECODE", None)  # the unmutated runs may cache bytecode (not the mutants)
        os.environ.setdefault("MPLBACKEND", "Agg")
        print(f"copy: {n} files in {tree}; CPU {cpu}, nice {os.nice(0)}; "
              f"mutants: " + ", ".join(f"{m} {len(chosen[m])}/{len(mutants[m])}" for m in modules))

        candidates = {m: candidate_tests(tree, m) for m in modules}
        all_tests = sorted({t for ts in candidates.values() for t in ts})
        args.cache_dir.mkdir(parents=True, exist_ok=True)
        warmed = warm_imports(tree, all_tests, logs, args.cache_dir)
        print(f"warmed {warmed} third-party modules in {time.perf_counter() - t_start:.0f} s")

        args.cache_dir.mkdir(parents=True, exist_ok=True)
        traces = {}
        t_trace = time.perf_counter()
        for test in all_tests:
            t0 = time.perf_counter()
            # every judged file is traced: one record serves every module
            data = trace_test_file(tree, test, targets, args.cache_dir, logs, args.fresh, args.trace_timeout)
            if data is not None:
                traces[test] = data
                n_tests = len(data["tests"])
                print(f"  traced {test}: {n_tests} tests, "
                      + ("cached" if data.get("cached") else f"{time.perf_counter() - t0:.0f} s"), flush=True)
        for target in targets.values():
            target.drop_bytecode()
        print(f"tracing: {time.perf_counter() - t_trace:.0f} s")

        results = []
        summary = {}
        for module in modules:
            cov = Coverage()
            for test in candidates[module]:
                if test in traces:
                    cov.add(test, traces[test])
            fixture_cost = {}
            for test in candidates[module]:
                if test in traces:
                    for k, v in traces[test]["fixtures"].items():
                        fixture_cost[k] = v["cost"]
            print(f"\n== {module}: {len(chosen[module])} mutants (of {len(mutants[module])}); tests: "
                  + ", ".join(candidates[module]))
            if cov.failing:
                print("  left out, failing unmutated: " + ", ".join(cov.failing))
            t_module = time.perf_counter()
            counts = {"killed": 0, "timeout": 0, "survived": 0, "not covered": 0, "error": 0}
            for i, m in enumerate(chosen[module]):
                tests, how = cov.covering(m.file, m.first_line or m.line, m.end_line)
                row = {**{k: v for k, v in asdict(m).items() if k != "source"}, "how": how, "tests": len(tests)}
                if not tests:
                    row.update(result="not covered", seconds=0.0, by="")
                else:
                    tests.sort(key=lambda n: (cov.tests[n]["cost"], n))
                    files = sorted({cov.tests[n]["file"] for n in tests})
                    fixtures = {k for n in tests for k in cov.tests[n]["fixtures"]}
                    estimate = sum(cov.tests[n]["own"] for n in tests) + sum(fixture_cost.get(k, 0) for k in fixtures)
                    timeout = args.timeout_factor * estimate + 60
                    result, seconds, by = run_mutant(tree, targets[m.file], m, tests, files, timeout, logs,
                                                     len(results))
                    row.update(result=result, seconds=seconds, by=by, timeout_s=timeout)
                counts[row["result"]] += 1
                results.append(row)
                mark = {"killed": ".", "timeout": "T", "survived": "S", "not covered": "N", "error": "E"}
                print(f"  [{i + 1}/{len(chosen[module])}] {mark[row['result']]} {m.where} {m.describe()}"
                      f" ({row['seconds']:.0f} s, {len(tests)} tests)", flush=True)
            total = len(chosen[module])
            killed = counts["killed"] + counts["timeout"]
            scored = total - counts["error"]
            summary[module] = {**counts, "mutants": total, "generated": len(mutants[module]),
                               "score": killed / scored if scored else float("nan"),
                               "seconds": time.perf_counter() - t_module}
            if args.json:  # after each module, so that a stopped run keeps what it measured
                args.json.parent.mkdir(parents=True, exist_ok=True)
                args.json.write_text(json.dumps({"summary": summary, "mutants": results,
                                                 "candidates": candidates}, indent=1))

        print("\n" + "=" * 78)
        print(f"{'module':<10} {'mutants':>9} {'killed':>7} {'timeout':>7} {'survived':>8} {'uncovered':>9} "
              f"{'error':>5} {'score':>6} {'time':>7}")
        for module in modules:
            s = summary[module]
            print(f"{module:<10} {s['mutants']:>4}/{s['generated']:<4} {s['killed']:>7} {s['timeout']:>7} "
                  f"{s['survived']:>8} {s['not covered']:>9} {s['error']:>5} {100 * s['score']:>5.1f}% "
                  f"{s['seconds']:>6.0f}s")
        all_killed = sum(s["killed"] + s["timeout"] for s in summary.values())
        all_scored = sum(s["mutants"] - s["error"] for s in summary.values())
        print(f"{'all':<10} {all_scored:>9} {'':>7} {'':>7} {'':>8} {'':>9} {'':>5} "
              f"{100 * all_killed / max(all_scored, 1):>5.1f}%")
        print("\nSurvivors:")
        for row in results:
            if row["result"] in ("survived", "not covered"):
                note = " [no test runs this line]" if row["result"] == "not covered" else ""
                print(f"  {row['file']}:{row['line']}  {row['kind']}: `{_short(row['before'])}` -> "
                      f"`{_short(row['after'])}`{note}")
        errors = [r for r in results if r["result"] == "error"]
        for row in errors:
            print(f"  error (not scored): {row['file']}:{row['line']} {row['by']}")
        print(f"\nwall time {time.perf_counter() - t_start:.0f} s")
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps({"summary": summary, "mutants": results,
                                             "candidates": candidates}, indent=1))
        return 0
    finally:
        if args.keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
