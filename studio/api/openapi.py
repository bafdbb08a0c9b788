"""The OpenAPI document a client generator can use: request examples (the README's), one error model
``{detail, field}`` on every error response, only the status codes each route can answer, and the bearer
scheme (Swagger's Authorize button sends it).

Which errors a route can answer follows from what it is: every request can be refused by the security guard
(400 no Host, 401 no or wrong token when the server has one, 403 a foreign Host or Origin); one with a body
also 408 (body too slow) and 413 (too large); one on a session 404 (unknown session, or the item in its
path), 403 (another client's) and 409 (the session's state, a damaged session); one with a body, a checked
parameter or a command (POST, PUT, PATCH) 422; creating a session 500 when the installation lacks its
robots (and health 500, with its report rather than an error).
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

ERROR_SCHEMA: dict[str, Any] = {
    "title": "Error",
    "type": "object",
    "required": ["detail"],
    "properties": {
        "detail": {"type": "string", "description": "what is wrong, naming the field and what it accepts"},
        "field": {
            "anyOf": [{"type": "string"}, {"type": "null"}],
            "description": "the field (or header, or file) at fault, when there is one",
        },
    },
}

BROKEN_SCHEMA: dict[str, Any] = {
    "title": "HealthBroken",
    "type": "object",
    "required": ["status", "version", "missing"],
    "properties": {
        "status": {"const": "broken"},
        "version": {"type": "string"},
        "missing": {
            "type": "object",
            "additionalProperties": {"type": "string"},
            "description": "each missing folder, with what to do",
        },
    },
}
"""What ``GET /api/health`` answers with its 500."""

ERRORS = {
    400: "the request is malformed: no Host header, a Content-Length that is not a count, a body not UTF-8",
    401: "the server has a token and the request does not carry it (Authorization: Bearer <token>)",
    403: "a foreign Host or Origin, or another client's session",
    404: "unknown session, or unknown demonstration, reproduction or job in the path",
    408: "the request body did not come in time",
    409: "conflicts with the session's state (a job or a recording is running, no model yet, damaged)",
    413: "the request body is over the server's cap",
    422: "a field is out of range, malformed or inconsistent; detail and field name it",
    500: "the installation lacks its robots or pages",
}

EXAMPLES: dict[str, Any] = {
    "create_session": {"robot": "hoap3", "arm": "right", "task": "box"},
    "update_session": {"robot": "hoap2", "record_each_drag": True},
    "set_scene": {
        "objects": [
            {"name": "box", "kind": "box", "position": [0.18, -0.10, 0.325], "size": [0.12, 0.12, 0.03]},
            {"name": "wall", "kind": "obstacle", "position": [0.18, -0.20, 0], "size": [0.10, 0.03, 0.10]},
        ]
    },
    "auto_demonstrate": {"count": 5, "seed": 1},
    "upload_demonstration": {
        "t": [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8],
        "joint_names": ["r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow"],
        "joint_angles": [[0.1 * i, -0.2, 0.0, -0.05 * i] for i in range(10)],
        "keep": True,
    },
    "keep_demonstration": {"keep": True},
    "set_target": {"position": [0.18, -0.10, 0.40], "dt": 0.05},
    "train": {"components": "auto", "alphas": [0.2, 0.3, 0.5]},
    "reweight": {"alphas": [0.6, 0.2, 0.2]},
    "reproduce": {"method": "ds"},
    "start_relearning": {"method": "taguchi", "budget": 200, "seed": 1},
}
"""The JSON request body of each operation, as the README sends it."""


def _errors(path: str, method: str, operation: dict[str, Any]) -> list[int]:
    """The error statuses ``operation`` (``method`` on ``path``) can answer (see the module's words)."""
    codes = {400, 401, 403}
    body = "requestBody" in operation
    if body:
        codes |= {408, 413}
    if "{session_id}" in path:
        codes |= {404, 409}
    checked = [p for p in operation.get("parameters", []) if p["name"] not in ("session_id", "job_id")]
    if body or checked or method in ("post", "put", "patch"):
        codes.add(422)
    if operation.get("operationId") in ("create_session", "health") or "500" in operation["responses"]:
        codes.add(500)
    return sorted(codes)


def describe_operations(document: dict[str, Any]) -> dict[str, Any]:
    """``document`` with the error model, the bearer scheme and the examples (changed in place)."""
    components = document.setdefault("components", {})
    schemas = components.setdefault("schemas", {})
    schemas["Error"] = ERROR_SCHEMA
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)
    components["securitySchemes"] = {
        "bearer": {
            "type": "http",
            "scheme": "bearer",
            "description": "the token `studio serve --token` was started with (none: leave it empty)",
        }
    }
    error = {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}}
    for path, operations in document.get("paths", {}).items():
        for method, operation in operations.items():
            if not path.startswith("/api/"):
                continue
            operation["security"] = [{"bearer": []}, {}]  # the token is needed only when the server has one
            responses = operation["responses"]
            for code in [c for c in responses if c[0] in "45"]:
                del responses[code]
            for code in _errors(path, method, operation):
                responses[str(code)] = {"description": ERRORS[code], "content": error}
            if operation["operationId"] == "health":  # its 500 is the health report, naming what is missing
                report = {"application/json": {"schema": BROKEN_SCHEMA}}
                responses["500"] = {"description": ERRORS[500], "content": report}
            example = EXAMPLES.get(operation["operationId"])
            content = operation.get("requestBody", {}).get("content", {})
            if example is not None and "application/json" in content:
                content["application/json"]["example"] = example
    return document


def install_openapi(app: FastAPI) -> None:
    """Make ``app.openapi()`` build (once) the document :func:`describe_operations` completes."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            document = get_openapi(
                title=app.title,
                version=app.version,
                summary=app.summary,
                routes=app.routes,
                openapi_version=app.openapi_version,
                servers=app.servers,
            )
            app.openapi_schema = describe_operations(document)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
