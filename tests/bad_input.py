"""Shared pieces of the property-based bad-input tests (hypothesis): a CLI main called
in-process, the oracle every rejection must pass (exit code 2, exactly one line naming the file,
key or argument, no traceback) and mutations of a shipped YAML file that are always invalid."""

from __future__ import annotations

import copy
import io
import math
from collections.abc import Callable, Iterator
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

#: Reproducible in CI: the same examples every run, no example database, no deadline.
SETTINGS: dict[str, Any] = {
    "deadline": None,
    "derandomize": True,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}

Path_ = tuple[Any, ...]  # a key path into a YAML document: str keys, int list indices


@dataclass(frozen=True)
class Outcome:
    code: int | str | None
    err: str
    out: str


def call(main: Callable[[list[str]], int], argv: list[str]) -> Outcome:
    """Run a CLI main in-process; any exception other than SystemExit propagates (a traceback)."""
    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return Outcome(code, err.getvalue(), out.getvalue())


def assert_rejected(o: Outcome, prog: str, *needles: str) -> str:
    """Exit code 2 and exactly one line `PROG: error: ...` holding every needle; returns it."""
    lines = o.err.splitlines()
    assert o.code == 2, f"exit code {o.code!r}, stderr {o.err!r}"
    assert "Traceback" not in o.err, o.err
    assert len(lines) == 1, f"not one line: {o.err!r}"
    assert lines[0].startswith(f"{prog}: error: "), lines[0]
    for n in needles:
        assert n in lines[0], f"{n!r} not in {lines[0]!r}"
    return lines[0]


def mutated_file_check(
    folder: Path,
    main: Callable[[list[str]], int],
    prog: str,
    argv_of: Callable[[Path], list[str]],
    assert_clean: Callable[[Path], None],
    needle_of: Callable[[Any], str] = lambda m: m.needle,
) -> Callable[[tuple[str, Any]], None]:
    """The oracle for one (name, Mutation): the mutated text written to a fresh file under
    `folder`, `main` called on argv_of(file), rejected by a line naming that file, and
    `assert_clean(folder)` (no output left) once the file is removed again."""
    seen = [0]

    def check(case: tuple[str, Any]) -> None:
        name, m = case
        seen[0] += 1
        f = folder / f"{name}-{seen[0]}.yaml"
        f.write_bytes(m.text.encode())
        try:
            o = call(main, argv_of(f))
        finally:
            f.unlink()
        assert str(f) in assert_rejected(o, prog, needle_of(m))
        assert_clean(folder)

    return check


def run_examples(strategy: st.SearchStrategy, check: Callable[[Any], None], n: int) -> int:
    """Run `check` on `n` generated examples (SETTINGS); returns how many ran."""
    count = 0

    @settings(max_examples=n, **SETTINGS)
    @given(strategy)
    def prop(case: Any) -> None:
        nonlocal count
        count += 1
        check(case)

    prop()
    print(f"{n} requested, {count} generated bad inputs checked")
    return count


# ---- YAML mutations -------------------------------------------------------------------------


@dataclass(frozen=True)
class Mutation:
    """A mutated YAML file and what its one-line rejection must name."""

    text: str
    needle: str  # a key name, or the reason for text that is no YAML mapping
    what: str  # for failure messages

    def __repr__(self) -> str:  # hypothesis prints the falsifying example with this
        return f"Mutation({self.what})"


def walk(node: Any, path: Path_ = ()) -> Iterator[tuple[Path_, Any]]:
    """Every (path, value) of a YAML document, depth first."""
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, (*path, i))


def is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def last_key(path: Path_) -> str:
    """The innermost mapping key of a path (what an error message names)."""
    return next(str(p) for p in reversed(path) if isinstance(p, str))


def _set(data: dict, path: Path_, value: Any) -> dict:
    out = copy.deepcopy(data)
    node = out
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return out


def _delete(data: dict, path: Path_) -> dict:
    out = copy.deepcopy(data)
    node = out
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]
    return out


def exists(data: dict, path: Path_) -> bool:
    node: Any = data
    for p in path:
        try:
            node = node[p]
        except (KeyError, IndexError, TypeError):
            return False
    return True


def dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False)


NOT_A_NUMBER = st.one_of(
    st.booleans(),
    st.text(alphabet="abcxyz_ ", min_size=1, max_size=6),
    st.lists(st.integers(0, 3), min_size=0, max_size=2),
    st.dictionaries(st.sampled_from(["a", "b"]), st.integers(0, 3), min_size=1, max_size=1),
)
NON_POSITIVE = st.one_of(st.just(0), st.just(0.0), st.floats(-1e6, -1e-9), st.integers(-1000, -1))
BREAKERS = ("key: [1, 2\n", 'key: "unterminated\n', "a: b: c\n")


def yaml_mutations(
    text: str,
    required: list[Path_],
    positive: list[Path_],
    fixed_lists: Callable[[Path_], bool] = lambda p: True,
) -> st.SearchStrategy[Mutation]:
    """Always-invalid mutations of a YAML file: a required key deleted, an unknown key added,
    a number made NaN/inf, of the wrong type, or zero/negative where it must be positive, a
    fixed-length list of numbers shortened or lengthened, broken syntax, no mapping at all."""
    data = yaml.safe_load(text)
    nodes = list(walk(data))
    dicts = [p for p, v in nodes if isinstance(v, dict)]
    numbers = [p for p, v in nodes if is_number(v) and any(isinstance(k, str) for k in p)]
    lists = [
        p
        for p, v in nodes
        if isinstance(v, list) and v and all(map(is_number, v)) and fixed_lists(p)
    ]
    required = [p for p in required if exists(data, p)]
    positive = [p for p in positive if exists(data, p)]
    kinds = [
        st.sampled_from(required).map(
            lambda p: Mutation(dump(_delete(data, p)), last_key(p), f"delete {p}")
        ),
        st.tuples(st.sampled_from(dicts), st.from_regex(r"[a-z]{1,8}", fullmatch=True)).map(
            lambda a: Mutation(
                dump(_set(data, (*a[0], f"zz_{a[1]}"), 1)),
                f"zz_{a[1]}",
                f"unknown key zz_{a[1]} at {a[0]}",
            )
        ),
        st.tuples(st.sampled_from(numbers), st.sampled_from([math.nan, math.inf, -math.inf])).map(
            lambda a: Mutation(dump(_set(data, *a)), last_key(a[0]), f"{a[0]} = {a[1]}")
        ),
        st.tuples(st.sampled_from(numbers), NOT_A_NUMBER).map(
            lambda a: Mutation(dump(_set(data, *a)), last_key(a[0]), f"{a[0]} = {a[1]!r}")
        ),
        st.tuples(st.sampled_from(positive), NON_POSITIVE).map(
            lambda a: Mutation(dump(_set(data, *a)), last_key(a[0]), f"{a[0]} = {a[1]!r}")
        ),
        st.tuples(st.sampled_from(lists), st.booleans()).map(lambda a: _resized(data, *a)),
        st.tuples(st.integers(0, len(text)), st.sampled_from(["\x00", "\x07", "\x1b"])).map(
            lambda a: Mutation(
                text[: a[0]] + a[1] + text[a[0] :],
                "YAML syntax error",
                f"control character at {a[0]}",
            )
        ),
        st.sampled_from(BREAKERS).map(
            lambda b: Mutation(text + b, "YAML syntax error", f"appended {b!r}")
        ),
        st.sampled_from(["", "- a\n", "42\n", "just text\n"]).map(
            lambda t: Mutation(t, "expected a mapping", f"document {t!r}")
        ),
    ]
    return st.one_of(kinds)


def _resized(data: dict, path: Path_, shorter: bool) -> Mutation:
    node: Any = data
    for p in path:
        node = node[p]
    new = node[:-1] if shorter else [*node, 0.5]
    return Mutation(dump(_set(data, path, new)), last_key(path), f"{path} -> {len(new)} numbers")
