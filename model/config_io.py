"""Read YAML files into validated pydantic models, with one-line errors naming file, key, reason."""

from __future__ import annotations

import json
import math
import re
from importlib.resources import files
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

T = TypeVar("T", bound=BaseModel)

#: The shipped `configs/` (package data: the repository's folder in an editable install).
CONFIG_DIR = Path(str(files("configs")))


class ConfigError(ValueError):
    """A configuration file or value is unusable; the message is one line for the user."""


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader reading YAML 1.2 floats: `1e-8` and `1.0e4` are numbers, not strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


class StrictModel(BaseModel):
    """Base for config objects: unknown keys are errors, values are finite, objects are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _key_path(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts) or "<top>"


def _first_nonfinite(node: Any, loc: tuple[Any, ...] = ()) -> tuple[Any, ...] | None:
    if isinstance(node, float) and not math.isfinite(node):
        return loc
    if isinstance(node, dict):
        for k, v in node.items():
            hit = _first_nonfinite(v, (*loc, k))
            if hit is not None:
                return hit
    if isinstance(node, list):
        for i, v in enumerate(node):
            hit = _first_nonfinite(v, (*loc, i))
            if hit is not None:
                return hit
    return None


def read_yaml(path: Path) -> dict[str, Any]:
    """Parse a YAML mapping; raise ConfigError naming the file on any problem."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = yaml.load(text, Loader=_Loader)  # a SafeLoader: builds no objects
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        if isinstance(exc, yaml.reader.ReaderError):  # a character YAML does not allow
            where = f" at line {text.count(chr(10), 0, exc.position) + 1}"
        problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or "invalid YAML"
        raise ConfigError(f"{path}: YAML syntax error{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level")
    return data


def validate(data: dict[str, Any], cls: type[T], source: str) -> T:
    """Validate `data` into `cls`; the error names `source`, the first bad key and the reason.

    Strictly, as if the YAML were JSON: a number must be a number (not `true` or `"0.5"`), an
    integer an integer; lists may stand for tuples."""
    bad = _first_nonfinite(data)
    if bad is not None:
        raise ConfigError(f"{source}: {_key_path(bad)}: must be a finite number (got NaN or inf)")
    try:
        text = json.dumps(data)
    except (TypeError, ValueError) as exc:  # e.g. a YAML date or a non-string mapping key
        raise ConfigError(f"{source}: unsupported value ({exc})") from None
    try:
        return cls.model_validate_json(text, strict=True)
    except ValidationError as exc:
        errors = exc.errors()
        # an unknown key first: a typo in a key name also shows up as a missing required key
        err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        where = f"{_key_path(tuple(err['loc']))}: " if err["loc"] else ""
        raise ConfigError(f"{source}: {where}{msg}") from None


def load_config(path: Path | str, cls: type[T]) -> T:
    """Read and validate one YAML file."""
    path = Path(path)
    return validate(read_yaml(path), cls, str(path))
