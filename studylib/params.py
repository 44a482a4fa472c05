"""Typed study parameters.

Each study declares one frozen dataclass derived from :class:`StudyParams`: its fields are exactly
the names of the notebook's ``parameters`` cell, with their types. The notebook's cell holds the
``default`` profile's values; the study module holds the ``ci`` and ``paper`` overrides. Values are
checked on construction, so a misspelt name or a value of the wrong type stops a run before it
starts, with a message naming the parameter and the accepted ones.
"""

from __future__ import annotations

import ast
import dataclasses
import typing
from dataclasses import dataclass, fields


class ParameterError(ValueError):
    """A parameter name or value that a study does not accept."""


def _type_name(tp) -> str:
    if typing.get_origin(tp) is tuple:
        (inner, *_rest) = typing.get_args(tp)
        return f"tuple of {inner.__name__}"
    return getattr(tp, "__name__", str(tp))


def _coerce(name: str, value, tp):
    """``value`` as type ``tp`` (int → float allowed, list → tuple), or ParameterError."""
    origin = typing.get_origin(tp)
    if origin is tuple:
        inner = typing.get_args(tp)[0]
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"parameter {name!r} must be a {_type_name(tp)}, got {value!r}")
        return tuple(_coerce(f"{name}[{i}]", v, inner) for i, v in enumerate(value))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"parameter {name!r} must be a float, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"parameter {name!r} must be an int, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"parameter {name!r} must be True or False, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ParameterError(f"parameter {name!r} must be a str, got {value!r}")
        return value
    raise TypeError(f"unsupported parameter type {tp!r} for {name!r}")


@dataclass(frozen=True)
class StudyParams:
    """Parameters every study has. ``out_dir``/``data_dir`` empty = the project defaults."""

    profile: str
    out_dir: str
    data_dir: str
    seed: int
    progress: bool

    def __post_init__(self):
        hints = typing.get_type_hints(type(self))
        for f in fields(self):
            object.__setattr__(self, f.name, _coerce(f.name, getattr(self, f.name), hints[f.name]))
        if self.profile not in ("ci", "default", "paper", "custom"):
            raise ParameterError(f"parameter 'profile' must be ci, default, paper or custom, "
                                 f"got {self.profile!r}")
        self.check()

    def check(self) -> None:
        """Study-specific range checks; raise ParameterError. Override in subclasses."""

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def types(cls) -> dict[str, str]:
        hints = typing.get_type_hints(cls)
        return {f.name: _type_name(hints[f.name]) for f in fields(cls)}

    @classmethod
    def check_names(cls, values: typing.Mapping) -> None:
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            raise ParameterError(
                f"unknown parameter{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
                f"accepted: {', '.join(cls.names())}")

    @classmethod
    def from_values(cls, values: typing.Mapping):
        """Build from a complete mapping of values; unknown or missing names are errors."""
        cls.check_names(values)
        missing = [n for n in cls.names() if n not in values]
        if missing:
            raise ParameterError(f"missing parameter(s) {', '.join(missing)}")
        return cls(**{n: values[n] for n in cls.names()})

    @classmethod
    def from_namespace(cls, namespace: typing.Mapping):
        """Build from the notebook's globals: takes exactly this class's field names."""
        return cls.from_values({n: namespace[n] for n in cls.names() if n in namespace})

    def as_dict(self) -> dict:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in fields(self)}

    def replace(self, **changes):
        self.check_names(changes)
        return dataclasses.replace(self, **changes)


def parse_cli_value(text: str):
    """A ``-p NAME VALUE`` string as a Python literal when it is one, else the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        lowered = text.strip().lower()
        if lowered in ("true", "false"):
            return lowered == "true"
        return text


def parse_parameters_cell(source: str) -> dict:
    """Literal assignments ``name = value`` of a notebook's parameters cell, in order."""
    values = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            values[node.targets[0].id] = ast.literal_eval(node.value)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            values[node.target.id] = ast.literal_eval(node.value)
        elif not isinstance(node, ast.Expr):  # comments vanish; bare strings are allowed
            raise ParameterError(f"parameters cell may hold only literal assignments (line {node.lineno})")
    return values


__all__ = ["ParameterError", "StudyParams", "parse_cli_value", "parse_parameters_cell"]
