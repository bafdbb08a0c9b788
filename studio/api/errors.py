"""The 422 answer to a request the schemas refuse: each bad field named with the value and what it accepts.

pydantic says "Input should be less than or equal to 5"; the answer says "objects.0.position.0: 7.0, expected
a number in [-5, 5]", reading the accepted range (or the choices of a union) from the route's OpenAPI schema.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

_BOUNDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")


def describe(
    errors: Iterable[Mapping[str, Any]], operation: Mapping[str, Any] | None, openapi: Mapping
) -> str:
    """One sentence per bad field (the first 10) of pydantic ``errors``, for the route whose OpenAPI
    ``operation`` (None if unknown) is in the document ``openapi``."""
    messages: dict[str, str] = {}
    for error in list(errors)[:10]:
        if error.get("type") == "json_invalid":
            messages.setdefault(
                "body", f"body: malformed JSON ({error.get('ctx', {}).get('error', 'invalid')})"
            )
            continue
        loc = tuple(error.get("loc", ()))
        schema, path = _leaf(loc, operation, openapi)
        name = ".".join(path) or "body"
        accepted = None if schema is None else _accepted(schema, openapi)
        if accepted is None or "input" not in error or error.get("type") == "missing":
            messages.setdefault(name, f"{name}: {error.get('msg')}")
        else:
            messages[name] = f"{name}: {_brief(error['input'])}, expected {accepted}"
    return "; ".join(messages.values())


def bad_field(
    errors: Iterable[Mapping[str, Any]], operation: Mapping[str, Any] | None, openapi: Mapping
) -> str:
    """The first bad field of pydantic ``errors``, as :func:`describe` names it ("body" for the body)."""
    first = next(iter(errors), None)
    if first is None or first.get("type") == "json_invalid":
        return "body"
    return ".".join(_leaf(tuple(first.get("loc", ())), operation, openapi)[1]) or "body"


def _leaf(
    loc: tuple[Any, ...], operation: Mapping[str, Any] | None, openapi: Mapping
) -> tuple[Mapping[str, Any] | None, list[str]]:
    """The schema at ``loc`` (None where the walk loses it) and the field path, without the union
    members' tags that pydantic puts in ``loc``."""
    path = [str(p) for p in loc[1:]]
    if operation is None or not loc:
        return None, path
    where, rest = loc[0], list(loc[1:])
    if where == "body":
        schema = operation.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema")
    else:
        name = rest.pop(0) if rest else None
        schema = next(
            (p.get("schema") for p in operation.get("parameters", []) if p.get("name") == name), None
        )
        path = [str(name)] + [str(p) for p in rest]
    path = path[: len(path) - len(rest)]
    for key in rest:
        schema = _resolve(schema, openapi)
        if schema is None:
            return None, path + [str(key)]
        if isinstance(key, int) and "items" in schema:
            schema = schema["items"]
        elif key in schema.get("properties", {}):
            schema = schema["properties"][key]
        elif "anyOf" in schema:  # a union member's tag: no field of its own
            continue
        else:
            return None, path + [str(key)]
        path.append(str(key))
    return _resolve(schema, openapi), path


def _resolve(schema: Mapping[str, Any] | None, openapi: Mapping) -> Mapping[str, Any] | None:
    """``schema`` with its ``$ref`` followed (into ``#/components/schemas``)."""
    while schema is not None and "$ref" in schema:
        schema = openapi.get("components", {}).get("schemas", {}).get(schema["$ref"].rsplit("/", 1)[-1])
    return schema


def _accepted(schema: Mapping[str, Any], openapi: Mapping) -> str | None:
    """What ``schema`` accepts in words: a number or integer range, choices, or the union of those."""
    if "anyOf" in schema:
        parts = [
            _accepted(_resolve(s, openapi) or {}, openapi) for s in schema["anyOf"] if s.get("type") != "null"
        ]
        return " or ".join(p for p in parts if p) or None
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(repr(v) for v in schema["enum"])
    if schema.get("type") in ("number", "integer") and any(b in schema for b in _BOUNDS):
        kind = "an integer" if schema["type"] == "integer" else "a number"
        low = schema.get("minimum", schema.get("exclusiveMinimum", "-inf"))
        high = schema.get("maximum", schema.get("exclusiveMaximum", "inf"))
        left = "(" if "exclusiveMinimum" in schema or "minimum" not in schema else "["
        right = ")" if "exclusiveMaximum" in schema or "maximum" not in schema else "]"
        return f"{kind} in {left}{_number(low)}, {_number(high)}{right}"
    return None


def _brief(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _number(value: Any) -> str:
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() else f"{value:g}"
    return str(value)
