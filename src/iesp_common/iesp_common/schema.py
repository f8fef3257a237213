"""The project's one way of validating an input (a file's data or a node's parameters): pydantic v2
models whose fields are built from :class:`iesp_common.limits.Range`, and the error lines users read.

* :class:`StrictModel`: the base of every model: unknown keys are errors that list the allowed
  keys (a typo never passes silently), instances are frozen.
* :func:`number` / :func:`optional_number`: a float field within a Range (a bool or a string is no
  number; NaN and inf are refused), with its description, unit and bounds in the JSON Schema.
  :func:`within` / :func:`in_range`: the same rule for another type (an int).
* :func:`problem`: the error a validator raises for a rule of its own (``why`` about ``value``).
* :func:`error_text`: a ValidationError as one line per problem,
  ``<source>: field '<dotted.path>' = <value excerpt>: <why>`` (at most MAX_LISTED_PROBLEMS).

Used by the scenario files (``iesp_scenario.scenario``), the campaign files
(``iesp_tools.campaign``), the car parameter files (``iesp_vehicle_sim.params``) and the nodes'
ROS parameters (``iesp_common.ros.declare_parameters``). ROS-free.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from typing import Annotated, Iterable, Optional

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from .config import excerpt
from .limits import Range

#: at most this many problems are listed in one error
MAX_LISTED_PROBLEMS = 10
#: the pydantic error type of :func:`problem`
RULE_ERROR = "iesp_rule"
#: the value of a missing field in :func:`problem_parts`
MISSING = object()


def problem(why: str, value, *loc):
    """The error a validator raises for a rule pydantic has no type for: ``why`` about ``value``
    at ``loc`` (field names / list indices below the validated model)."""
    return PydanticCustomError(RULE_ERROR, "{why}", {"why": why, "value": value, "loc": loc})


def in_range(r: Range, v, note: str = ""):
    """``v`` if it is in ``r``, else the error naming the range (and ``note``: why the rule)."""
    if v not in r:
        raise problem(f"must be {r.requirement()}" + (f" ({note})" if note else ""), v)
    return v


def within(r: Range, note: str = "") -> AfterValidator:
    """The validator of a value that must be in ``r``."""
    return AfterValidator(lambda v: in_range(r, v, note))


def described(description: str, unit: str | None) -> str:
    """``description [unit]`` (the unit left out when empty)."""
    return f"{description} [{unit}]" if unit else description


def by_rule(check):
    """An AfterValidator function for a name a registry's rule decides (e.g. ``controller_problem``,
    ``tyre_model_problem``: None when the name is fine, else why): the name, or the error."""
    def validate(name):
        why = check(name)
        if why:
            raise problem(why, name)
        return name
    return validate


def required(what: str):
    """An AfterValidator function for a string that must not be empty (``what``: what it names)."""
    def validate(text):
        if not text:
            raise problem(f"must be given ({what})", text)
        return text
    return validate


def number(r: Range, description: str, unit: str | None = None, note: str = ""):
    """An annotated float field within ``r`` (a bool or a string is no number; NaN and inf are
    refused), with its bounds and ``description`` (+ the unit: ``unit``, by default ``r``'s) in the
    JSON Schema. ``note``: why the rule, added to its error. ``r`` itself is kept in the field's
    metadata (:func:`range_of`: a ROS parameter's descriptor range)."""
    return Annotated[float, Field(strict=True, allow_inf_nan=False,
                                  description=described(description, r.unit if unit is None else unit),
                                  json_schema_extra=r.json_schema()), within(r, note), r]


def integer(r: Range, description: str):
    """An annotated int field within ``r`` (a bool or a float is no integer), like :func:`number`."""
    return Annotated[int, Field(strict=True, description=described(description, r.unit),
                                json_schema_extra=r.json_schema()), within(r), r]


def range_of(field) -> Range | None:
    """The Range a :func:`number` / :func:`integer` field (a pydantic FieldInfo) was built with."""
    return next((m for m in field.metadata if isinstance(m, Range)), None)


def optional_number(r: Range, description: str):
    """:func:`number` or null (give the field the default None)."""
    return Annotated[Optional[Annotated[float, Field(strict=True, allow_inf_nan=False), within(r)]],
                     Field(description=described(description, r.unit), json_schema_extra=r.json_schema())]


class StrictModel(BaseModel):
    """Base of the project's models: unknown keys are errors that list the allowed keys (the YAML
    names, i.e. the aliases)."""
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=False)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            allowed = [f.alias or n for n, f in cls.model_fields.items()]
            for k in data:
                if k not in allowed:
                    raise problem(f"unknown key (allowed: {', '.join(sorted(allowed))})", data[k],
                                  k if isinstance(k, str) else repr(k))
        return data


# ---------------------------------------------------------------------- error lines

def _field_path(loc, union_tags: Iterable[str] = ()) -> str:
    """pydantic's location as the dotted path users see: ``trajectory.segments[2].length`` (the tag
    of a discriminated union, one of ``union_tags`` (any tag key's), which pydantic puts after the
    list index, is left out)."""
    union_tags = _all_tags(union_tags)
    out = ""
    prev = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not (isinstance(prev, int) and part in union_tags and out.endswith("]")):
            key = part if len(str(part)) <= 60 else str(part)[:60] + "..."
            out += f".{key}" if out else str(key)
        prev = part
    return out or "<top>"


_TYPE_WORDS = {
    "missing": "missing required field",
    "float_type": "must be a number", "float_parsing": "must be a number",
    "int_type": "must be an integer", "int_parsing": "must be an integer", "int_from_float": "must be an integer",
    "bool_type": "must be a boolean", "bool_parsing": "must be a boolean",
    "finite_number": "must be finite",
    "string_type": "must be a string", "string_too_short": "must be a non-empty string",
    "list_type": "must be a list", "too_short": "must be a non-empty list",
    "model_type": "must be a mapping", "model_attributes_type": "must be a mapping", "dict_type": "must be a mapping",
    "invalid_key": "keys must be strings",
}


#: 1e-3, 4.0e3: numbers in YAML 1.2 and JSON, strings in YAML 1.1 (PyYAML), which needs the '.'
#: and the exponent's sign (1.0e-3, 4.0e+3)
_YAML11_EXPONENT = re.compile(r"([-+]?[0-9]+)(\.[0-9]*)?[eE]([-+]?)([0-9]+)")


def _tags(quoted: str) -> list:
    """``"'a', 'b'"`` (pydantic's ctx text) -> ['a', 'b']."""
    return re.findall(r"'([^']*)'", quoted or "")


def _all_tags(union_tags) -> tuple:
    """Every tag of ``union_tags``: the tags, or a mapping tag key -> its tags."""
    return tuple(t for tags in union_tags.values() for t in tags) if isinstance(union_tags, dict) else tuple(union_tags)


def problem_parts(err, union_tags: Iterable[str] = ()) -> tuple:
    """One pydantic error as (dotted field path, the value or None if the field is missing, why).
    ``union_tags``: the tags of the model's discriminated unions, or a mapping of each tag key
    (discriminator) to its tags (a missing tag then lists that key's only)."""
    # left out: the tags '<...>' of a union told apart by the value's type (a callable
    # Discriminator), and the '[key]' pydantic appends for a bad key of a mapping
    loc = [part for part in err["loc"] if not (isinstance(part, str) and (part == "[key]" or
                                                                          part.startswith("<") and part.endswith(">")))]
    value, kind, ctx = err.get("input"), err["type"], err.get("ctx") or {}
    if kind == RULE_ERROR:
        loc += ctx["loc"]
        value, why = ctx["value"], ctx["why"]
    elif kind == "union_tag_invalid":
        loc += _tags(ctx.get("discriminator"))
        value, why = ctx["tag"], "must be one of " + ", ".join(_tags(ctx.get("expected_tags")))
    elif kind == "union_tag_not_found":
        key = (_tags(ctx.get("discriminator")) or [None])[0]
        known = union_tags.get(key, ()) if isinstance(union_tags, dict) else union_tags
        tags = f" ({', '.join(known)})" if known else ""
        why = f"must be a mapping with a {ctx.get('discriminator', 'tag')}{tags}"
    elif kind == "literal_error":
        why = "must be one of " + ", ".join(_tags(ctx.get("expected", "")))
    else:
        why = _TYPE_WORDS.get(kind, err["msg"])
        m = _YAML11_EXPONENT.fullmatch(value.strip()) if kind == "float_type" and isinstance(value, str) else None
        if m:
            whole, fraction, sign, exponent = m.groups()
            why += f" (YAML reads {value.strip()} as text: write {whole}{fraction or '.0'}e{sign or '+'}{exponent})"
    return _field_path(loc, union_tags), MISSING if kind == "missing" else value, why


def _problem_line(source, err, union_tags: Iterable[str] = ()) -> str:
    """One pydantic error as ``<source>: field '<path>' = <value>: <why>``."""
    path, value, why = problem_parts(err, union_tags)
    if value is MISSING:
        return f"{source}: field '{path}': {why}"
    return f"{source}: field '{path}' = {excerpt(value)}: {why}"


def error_text(source, e: ValidationError, union_tags: Iterable[str] = ()) -> str:
    """A pydantic ValidationError as the lines users read: one ``<source>: field ...`` per problem
    (at most MAX_LISTED_PROBLEMS). ``union_tags``: the tags of the model's discriminated unions
    in lists (e.g. a trajectory segment's kinds), left out of the field paths and listed when a
    mapping has no tag."""
    union_tags = union_tags if isinstance(union_tags, dict) else tuple(union_tags)
    lines = [_problem_line(source, err, union_tags) for err in e.errors()[:MAX_LISTED_PROBLEMS]]
    if e.error_count() > MAX_LISTED_PROBLEMS:
        lines.append(f"{source}: ... and {e.error_count() - MAX_LISTED_PROBLEMS} more problems")
    return "\n".join(lines)


# ---------------------------------------------------------------------- command line

def check_files_main(argv, prog: str, what: str, schema, load, error, schema_note: str = "") -> int:
    """The ``main`` of a ``python -m <module> [--schema] FILE...``: prints ``schema()`` (the JSON
    Schema of ``what``) and checks each file with ``load`` (``FILE: ok``, or the ``error``'s lines on
    stderr and exit code 2)."""
    ap = argparse.ArgumentParser(prog=prog, description=f"Check {what}s, or print the {what}'s JSON Schema.")
    ap.add_argument("--schema", action="store_true", help=f"print the JSON Schema{schema_note}")
    ap.add_argument("files", nargs="*", help=f"{what}s to check")
    a = ap.parse_args(argv)
    if a.schema:
        print(json.dumps(schema(), indent=2))
    code = 0
    for f in a.files:
        try:
            load(f)
            print(f"{f}: ok")
        except error as e:
            print(e, file=sys.stderr)
            code = 2
    return code
