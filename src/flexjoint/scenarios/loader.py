"""Load a scenario (shipped name or TOML path), validate it, apply overrides.

Errors are :class:`ScenarioError` (a ``ValueError``) with a one-line message
``<file>: <field>: got <value>, expected <what>``; the field is the dotted path into the
TOML structure (list items by index, e.g. ``variants.1.controllers.0.tau``).
"""

from __future__ import annotations

import os
import tomllib
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from flexjoint._io import TomlInputError, read_toml
from flexjoint.errors import did_you_mean
from flexjoint.scenarios import build, validate
from flexjoint.scenarios import schema as S
from flexjoint.scenarios.errors import ScenarioError, from_parameter_error, short

__all__ = [
    "Scenario",
    "ScenarioError",
    "from_parameter_error",
    "load",
    "list_scenarios",
    "data_dir",
]


def data_dir() -> Path:
    """Folder of the shipped scenario files (package data)."""
    return Path(str(resources.files("flexjoint.scenarios") / "data"))


def _shipped() -> dict[str, Path]:
    return {p.stem: p for p in sorted(data_dir().glob("*.toml"))}


def list_scenarios() -> list[tuple[str, str]]:
    """The shipped scenarios as ``(name, title)`` pairs, in name order."""
    out = []
    for name, p in _shipped().items():
        with open(p, "rb") as f:
            out.append((name, str(tomllib.load(f).get("title", ""))))
    return out


# ---------------------------------------------------------------------------------------
# Error formatting
# ---------------------------------------------------------------------------------------
def _unwrap(tp):
    """Yield the BaseModel classes an annotation can hold (through Optional/list/Union)."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        yield from _unwrap(typing.get_args(tp)[0])
    elif origin in (typing.Union, list, tuple, dict) or str(origin) == "types.UnionType":
        for a in typing.get_args(tp):
            yield from _unwrap(a)
    elif isinstance(tp, type) and issubclass(tp, BaseModel):
        yield tp


def _model_at(path: list, raw: Any):
    """The schema model of the table at ``path`` (resolving ``kind`` tags from raw)."""
    cands: list = [S.ScenarioModel]
    node = raw
    for key in path:
        if isinstance(key, int):
            node = node[key] if isinstance(node, list) and key < len(node) else None
            continue
        model = _pick(cands, node)
        if model is None:
            return None
        f = model.model_fields.get(key)
        if f is None:
            return None
        node = node.get(key) if isinstance(node, dict) else None
        cands = list(_unwrap(f.annotation))
    return _pick(cands, node)


def _pick(cands: list, node: Any):
    if len(cands) == 1:
        return cands[0]
    kind = node.get("kind") if isinstance(node, dict) else None
    match = [
        c
        for c in cands
        if "kind" in c.model_fields and kind in typing.get_args(c.model_fields["kind"].annotation)
    ]
    return match[0] if match else None


def _field_path(loc: tuple, raw: Any) -> list:
    """Map a pydantic error location onto the TOML structure (dropping union tags)."""
    out: list = []
    node = raw
    for i, key in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(node, dict) and isinstance(key, str):
            if key in node:
                out.append(key)
                node = node[key]
            elif last:
                out.append(key)
            # else: a discriminator tag or a union member name, not part of the file
        elif isinstance(node, list) and isinstance(key, int):
            out.append(key)
            node = node[key] if key < len(node) else None
        else:
            break  # inside a value: the rest names union members, not file fields
    return out


def _dotted(path: list) -> str:
    return ".".join(str(p) for p in path) or "(top level)"


_TYPE_WORDS = {
    "string_type": "a string",
    "list_type": "a list",
    "dict_type": "a table",
    "model_type": "a table",
    "model_attributes_type": "a table",
    "bool_type": "true or false",
    "int_type": "an integer",
    "float_type": "a number",
    "tuple_type": "a list",
}


def _format_validation(file: str, err: ValidationError, raw: dict) -> ScenarioError:
    e = err.errors(include_url=False)[0]
    path = _field_path(tuple(e["loc"]), raw)
    field = _dotted(path)
    typ = e["type"]
    ctx = e.get("ctx") or {}
    inp = e.get("input")
    if typ == "missing":
        return ScenarioError(file, field, "missing, expected a value (required field)")
    if typ == "extra_forbidden":
        model = _model_at(path[:-1], raw)
        allowed = ", ".join(model.model_fields) if model is not None else "a documented key"
        return ScenarioError(file, field, f"unknown key, expected one of: {allowed}")
    if typ in ("union_tag_invalid", "union_tag_not_found"):
        field_k = _dotted(path + ["kind"]) if path[-1:] != ["kind"] else field
        got = ctx.get("tag", "nothing")
        return ScenarioError(
            file, field_k, f"got {short(got)}, expected one of {ctx.get('expected_tags', '')}"
        )
    if typ == "literal_error":
        return ScenarioError(file, field, f"got {short(inp)}, expected {ctx.get('expected')}")
    if typ == "value_error":
        msg = str(e["msg"]).removeprefix("Value error, ")
        return ScenarioError(file, field, f"got {short(inp)}, expected {msg}")
    if typ in ("too_short", "too_long"):
        lim = ctx.get("min_length") if typ == "too_short" else ctx.get("max_length")
        word = "at least" if typ == "too_short" else "at most"
        return ScenarioError(file, field, f"got {short(inp)}, expected {word} {lim} item(s)")
    if typ in _TYPE_WORDS:
        return ScenarioError(file, field, f"got {short(inp)}, expected {_TYPE_WORDS[typ]}")
    return ScenarioError(file, field, f"got {short(inp)}, expected {e['msg']}")


# ---------------------------------------------------------------------------------------
# Scenario
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the typed ``model``, the ``raw`` TOML data it came from and
    its ``source`` (file path); ``base_dir`` resolves relative paths (URDF files)."""

    model: S.ScenarioModel
    raw: dict
    source: str
    base_dir: str
    n: int
    derived: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def name(self) -> str:
        return self.model.name

    @property
    def title(self) -> str:
        return self.model.title

    @property
    def variants(self) -> list[str]:
        return [v.name for v in self.model.variants]

    @property
    def label(self) -> str:
        return os.path.basename(self.source)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A copy with values replaced at dotted paths, re-validated.

        Paths follow the TOML structure; list items by index or, for lists of named
        tables (variants, metrics, claims), by name: ``"friction.f_c"``,
        ``"variants.1.controllers.0.tau"``, ``"variants.dob.controllers.0.tau"``.
        """
        raw = _copy_tree(self.raw)
        for path, value in overrides.items():
            if not isinstance(path, str) or not path:
                raise ScenarioError(self.label, str(path), "expected a dotted path")
            keys = path.split(".")
            node: Any = raw
            for i, k in enumerate(keys):
                last = i == len(keys) - 1
                where = ".".join(keys[: i + 1])
                if isinstance(node, list):
                    idx = _list_index(node, k)
                    if idx is None:
                        raise ScenarioError(
                            self.label,
                            where,
                            f"unknown path, expected an index 0..{len(node) - 1}"
                            " or the name of an item",
                        )
                    if last:
                        node[idx] = value
                    else:
                        node = node[idx]
                elif isinstance(node, dict):
                    if last:
                        node[k] = value
                    else:
                        if k not in node:
                            model = _model_at([_as_key(x) for x in keys[:i]], raw)
                            if model is None or k not in model.model_fields:
                                raise ScenarioError(
                                    self.label,
                                    where,
                                    "unknown path, expected a field of the format",
                                )
                            node[k] = {}
                        node = node[k]
                else:
                    raise ScenarioError(
                        self.label, where, f"unknown path ({'.'.join(keys[:i])} is a value)"
                    )
        return _validate(raw, self.source, self.base_dir)


def _as_key(x: str):
    return int(x) if x.isdigit() else x


def _copy_tree(node: Any) -> Any:
    """A copy of a parsed TOML document: new dicts and lists, the same (immutable)
    numbers, strings and dates (what ``copy.deepcopy`` gives, several times faster)."""
    if isinstance(node, dict):
        return {k: _copy_tree(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy_tree(v) for v in node]
    if isinstance(node, tuple):  # (a value an override put there)
        return tuple(_copy_tree(v) for v in node)
    return node


def _list_index(node: list, k: str):
    if k.isdigit():
        i = int(k)
        return i if i < len(node) else None
    for i, item in enumerate(node):
        if isinstance(item, dict) and (item.get("name") == k or item.get("id") == k):
            return i
    return None


def load(name_or_path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario: a shipped name (see :func:`list_scenarios`) or a
    path to a TOML file.

    Raises
    ------
    ScenarioError
        One line ``file: field: expected ...``.
    """
    text = os.fspath(name_or_path)
    shipped = _shipped()
    if text in shipped:
        path = shipped[text]
    else:
        path = Path(text)
        if not path.is_file():
            names = ", ".join(shipped)
            raise ScenarioError(
                text,
                "file",
                f"not found, expected a TOML file or one of: {names}" + did_you_mean(text, shipped),
            )
    label = str(path)
    try:
        raw = read_toml(path)
    except TomlInputError as e:
        raise ScenarioError(label, e.where, e.detail) from None
    except OSError as e:
        raise ScenarioError(label, "file", f"cannot be read ({e.strerror})") from None
    return _validate(raw, label, str(path.resolve().parent))


def _validate(raw: dict, source: str, base_dir: str) -> Scenario:
    label = source
    try:
        model = S.ScenarioModel.model_validate(raw)
    except ValidationError as e:
        raise _format_validation(label, e, raw) from None
    n = build.robot_dof(model, label, base_dir)
    sc = Scenario(model=model, raw=raw, source=source, base_dir=base_dir, n=n)
    validate.check(sc)
    return sc
