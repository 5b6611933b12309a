"""The project's file schemas on pydantic (v2): value types and one-line error messages.

The files users write (hyperparameter files, suite files, stored run configurations) are
described by pydantic models built from the types here; :func:`first_error` turns pydantic's
:class:`~pydantic.ValidationError` into the project's one-line message that names the field by
its location (``policy_kwargs.net_arch[1] must be a whole number in [1, 65536], got 0``).

The value rules are the env's (``buv_gym.validation``): a number is a Python or NumPy real that
is not a bool and not a string, finite; a whole number may be written as a whole float (YAML's
``1.0e6``); a flag is ``true`` or ``false``. pydantic is imported by this module, which only the
file readers import (the env's hot path does not).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types as at
import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag, ValidationError
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError

__all__ = [
    "Flag",
    "Model",
    "ValidationError",
    "choice",
    "either",
    "fail",
    "first_error",
    "real",
    "validate",
    "whole",
]


class Model(BaseModel):
    """A file section: unknown keys refused, values of their exact kind (no ``"2.0"`` for 2.0)."""

    model_config = ConfigDict(extra="forbid", strict=True, arbitrary_types_allowed=False)

    def given(self, raw: Any = None) -> dict[str, Any]:
        """The keys the file gave, checked, in the order of ``raw`` (the file's mapping) at every level;
        the keys it left out stay the library's defaults."""
        return _in_order(self.model_dump(exclude_unset=True), raw)


def _in_order(value: Any, raw: Any) -> Any:
    if isinstance(value, dict) and isinstance(raw, dict):
        keys = [k for k in raw if k in value] + [k for k in value if k not in raw]
        return {k: _in_order(value[k], raw.get(k)) for k in keys}
    return value


def _plain_number(v: Any) -> Any:
    """NumPy scalars as Python numbers (pydantic's strict mode takes Python's own)."""
    if isinstance(v, (np.integer, np.floating)):
        return v.item()
    return v


def _plain_whole(v: Any) -> Any:
    """A whole float (YAML's ``1.0e6``) or a NumPy integer as a Python int; the rest unchanged."""
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, float) and math.isfinite(v) and v.is_integer():
        return int(v)
    return v


def _plain_flag(v: Any) -> Any:
    return bool(v) if isinstance(v, np.bool_) else v


def real(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False, hi_open: bool = False) -> Any:
    """A finite number in [lo, hi] (an end open where asked), as a float."""
    bounds: dict[str, Any] = {}
    if math.isfinite(lo):
        bounds["gt" if lo_open else "ge"] = lo
    if math.isfinite(hi):
        bounds["lt" if hi_open else "le"] = hi
    return Annotated[float, BeforeValidator(_plain_number), Field(allow_inf_nan=False, **bounds)]


def whole(lo: int | None = None, hi: int | None = None) -> Any:
    """A whole number in [lo, hi], as an int (a whole float is taken, 2.5 is not)."""
    bounds: dict[str, Any] = {k: v for k, v in (("ge", lo), ("le", hi)) if v is not None}
    return Annotated[int, BeforeValidator(_plain_whole), Field(**bounds)]


Flag = Annotated[bool, BeforeValidator(_plain_flag)]


def choice(*options: str) -> Any:
    """One of ``options`` (strings)."""
    return Literal[options]


def either(kinds: dict[str, Any], pick: Any) -> Any:
    """A value of one of several kinds, told apart by ``pick(value) -> kind name``; errors name only
    the picked kind's problem (the kind names are in braces and left out of the field's location)."""
    members = tuple(Annotated[tp, Tag(f"{{{name}}}")] for name, tp in kinds.items())
    return Annotated[Union[members], Discriminator(lambda v: f"{{{pick(v)}}}")]  # noqa: UP007


def fail(message: str) -> PydanticCustomError:
    """An error for a custom value rule; ``message`` follows the field's name (``must be ...``)."""
    return PydanticCustomError("buv", message.replace("{", "{{").replace("}", "}}"))


# -- one-line messages ------------------------------------------------------------------------
def _shown(value: Any) -> str:
    """``repr(value)`` on one line, cut short when long (an array's repr spans lines)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else f"{text[:30]}... ({len(text)} characters)"


def _unwrap(tp: Any) -> tuple[Any, list[Any]]:
    """``Annotated[X, meta...]`` and ``X | None`` -> (X, meta)."""
    meta: list[Any] = []
    while True:
        args = get_args(tp)
        if get_origin(tp) is Annotated:
            tp, meta = args[0], [*meta, *args[1:]]
        elif get_origin(tp) in (Union, UnionType) and len(args) == 2 and type(None) in args:
            tp = args[0] if args[1] is type(None) else args[1]
        else:
            return tp, meta


def _leaf(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[Any, list[Any], type[BaseModel] | None]:
    """The declared type and metadata at ``loc`` (and the innermost model around it), for the messages."""
    tp: Any = model
    meta: list[Any] = []
    owner: type[BaseModel] | None = model
    for part in loc:
        tp, more = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            info: FieldInfo | None = tp.model_fields.get(part) if isinstance(part, str) else None
            if info is None:
                return None, [], tp
            owner = tp
            tp, meta = info.annotation, [info]
            continue
        if isinstance(part, str) and part.startswith("{"):  # a kind of an `either`
            for member in get_args(tp):
                inner, m = _unwrap(member)
                if any(isinstance(x, Tag) and x.tag == part for x in m):
                    tp, meta = inner, [x for x in m if not isinstance(x, Tag)]
                    break
            continue
        args = get_args(tp)
        if get_origin(tp) in (list, tuple) and args:
            tp, meta = args[0], []
        elif get_origin(tp) is dict and len(args) == 2:
            tp, meta = args[1], []
        else:
            return None, [], owner
    tp, more = _unwrap(tp)
    return tp, [*more, *meta], owner


def _path(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).startswith("{"):
            out += f".{part}" if out else str(part)
    return out


def _interval(meta: list[Any], whole_number: bool) -> str:
    lo = next((m for m in meta if isinstance(m, (at.Ge, at.Gt))), None)
    hi = next((m for m in meta if isinstance(m, (at.Le, at.Lt))), None)
    for m in meta:  # Field(ge=...) keeps its bounds in the metadata as annotated_types objects
        for sub in getattr(m, "metadata", ()):
            lo = sub if isinstance(sub, (at.Ge, at.Gt)) else lo
            hi = sub if isinstance(sub, (at.Le, at.Lt)) else hi
    left = "(" if isinstance(lo, at.Gt) else "["
    right = ")" if isinstance(hi, at.Lt) else "]"
    lo_v = getattr(lo, "gt", getattr(lo, "ge", None)) if lo is not None else None
    hi_v = getattr(hi, "lt", getattr(hi, "le", None)) if hi is not None else None
    fmt = (lambda x: str(int(x))) if whole_number else (lambda x: f"{x:g}")
    lo_s = "-inf" if lo_v is None else fmt(lo_v)
    hi_s = "inf" if hi_v is None else fmt(hi_v)
    return f"{left}{lo_s}, {hi_s}{right}"


BOUNDS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def validate(
    model: type[BaseModel], value: Any, where: str, error: type[Exception] = ValueError, valid_extra: Iterable[str] = ()
) -> Any:
    """``value`` validated by ``model``; its first problem raised as ``error`` with :func:`first_error`'s line."""
    try:
        return model.model_validate(value)
    except ValidationError as exc:
        raise error(first_error(exc, model, where, valid_extra)) from None


def first_error(exc: ValidationError, model: type[BaseModel], where: str = "", valid_extra: Iterable[str] = ()) -> str:
    """One line for the first problem of ``exc`` (all unknown keys of one mapping together), the field
    named by its location under ``where``; ``valid_extra``: more names listed as valid at the top."""
    errors = exc.errors(include_url=False)
    prefix = f"{where}: " if where else ""
    unknown = [e for e in errors if e["type"] == "extra_forbidden"]
    if unknown:
        parent = unknown[0]["loc"][:-1]
        names = [e["loc"][-1] for e in unknown if e["loc"][:-1] == parent]
        _, _, owner = _leaf(model, (*parent, "\0"))
        valid = sorted({*(owner.model_fields if owner else ()), *(valid_extra if not parent else ())})
        inside = where + (f": {_path(parent)}" if parent else "")
        return (
            f"unknown key(s) {', '.join(map(repr, sorted(names, key=str)))} in {inside}; valid keys: {', '.join(valid)}"
        )
    e = errors[0]
    loc = tuple(e["loc"])
    name = _path(loc)
    tp, meta, _ = _leaf(model, loc)
    hint = next((m.description for m in meta if isinstance(m, FieldInfo) and m.description), None)
    v = e.get("input")
    kind = e["type"]
    if kind in BOUNDS:
        is_whole = tp is int
        what = "a whole number in" if is_whole else "in"
        msg = f"must be {what} {_interval(meta, is_whole)}, got {_shown(v)}"
    elif kind == "float_type":
        msg = f"must be a number, got {_shown(v)}"
    elif kind == "finite_number":
        msg = f"must be finite, got {_shown(v)}"
    elif kind in ("int_type", "int_from_float"):
        msg = f"must be a whole number, got {_shown(v)}"
    elif kind == "bool_type":
        msg = f"must be true or false, got {_shown(v)}"
    elif kind == "literal_error":
        options = get_args(tp) if get_origin(tp) is Literal else ()
        listed = ", ".join(map(str, options)) or e["ctx"]["expected"]
        msg = f"must be {'one of ' if len(options) != 1 else ''}{listed}, got {_shown(v)}"
    elif kind in ("dict_type", "model_type", "model_attributes_type"):
        msg = f"must be a mapping, got {_shown(v)}"
    elif kind in ("list_type", "too_short"):
        msg = f"must be a non-empty list{' of ' + hint if hint else ''}, got {_shown(v)}"
        hint = None
    elif kind in ("string_type",):
        msg = f"must be a string, got {_shown(v)}"
    elif kind == "missing":
        msg = "is missing"
    elif kind == "buv":
        msg = e["msg"]
    elif kind == "value_error":
        msg = str(e["ctx"]["error"])
    else:
        msg = f"is not valid ({e['msg']}), got {_shown(v)}"
    tail = f" ({hint})" if hint and kind != "missing" else ""
    return f"{prefix}{name} {msg}{tail}" if name else f"{prefix}{msg}{tail}"
