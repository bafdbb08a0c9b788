"""The OpenAPI document a client generator can use (issue 13, point 6): operation ids, an example for each
request body (valid for its schema), the bearer scheme, one error model on every error response, and only
the statuses each route can answer."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from test_api import Api

from studio.api import schemas, teaching_schemas
from studio.api.app import create_app

ERROR_REF = "#/components/schemas/Error"


@pytest.fixture(scope="module")
def document() -> dict[str, Any]:
    return create_app().openapi()


def operations(document: dict[str, Any]) -> Iterator[tuple[str, str, dict[str, Any]]]:
    for path, methods in document["paths"].items():
        if path.startswith("/api/"):
            for method, operation in methods.items():
                yield path, method, operation


def test_every_request_body_has_an_example_its_schema_accepts(document: dict[str, Any]) -> None:
    bodies = 0
    for path, method, operation in operations(document):
        assert operation["operationId"], (method, path)
        for media, content in operation.get("requestBody", {}).get("content", {}).items():
            if content.get("schema", {}).get("format") == "binary":
                continue  # a zip archive: no text to show
            bodies += 1
            assert "example" in content, (method, path, media)
            if media == "application/json":
                name = content["schema"]["$ref"].rsplit("/", 1)[1]
                model = getattr(schemas, name, None) or getattr(teaching_schemas, name)
                model.model_validate(content["example"])  # raises if the example is not a valid body
    assert bodies >= 12


def test_the_bearer_scheme_is_declared_on_every_operation(document: dict[str, Any]) -> None:
    assert document["components"]["securitySchemes"]["bearer"] == {
        "type": "http",
        "scheme": "bearer",
        "description": document["components"]["securitySchemes"]["bearer"]["description"],
    }
    for path, method, operation in operations(document):
        assert {"bearer": []} in operation["security"], (method, path)


def test_every_error_response_is_the_one_error_model(document: dict[str, Any]) -> None:
    error = document["components"]["schemas"]["Error"]
    assert error["required"] == ["detail"] and set(error["properties"]) == {"detail", "field"}
    assert "HTTPValidationError" not in document["components"]["schemas"]
    for path, method, operation in operations(document):
        errors = {code: r for code, r in operation["responses"].items() if code[0] in "45"}
        assert {"400", "401", "403"} <= set(errors), (method, path)
        for code, response in errors.items():
            if (path, code) == ("/api/health", "500"):
                continue  # the health report, naming the missing folders
            assert response["content"]["application/json"]["schema"] == {"$ref": ERROR_REF}, (path, code)


def test_only_the_statuses_a_route_can_answer(document: dict[str, Any]) -> None:
    def codes(path: str, method: str) -> set[str]:
        return {c for c in document["paths"][path][method]["responses"] if c[0] in "45"}

    assert codes("/api/robots", "get") == {"400", "401", "403"}
    assert codes("/api/sessions/{session_id}", "get") == {"400", "401", "403", "404", "409"}
    assert codes("/api/sessions", "post") == {"400", "401", "403", "408", "413", "422", "500"}
    assert "422" in codes("/api/sessions/{session_id}/demonstrations/{k}", "get")  # k is checked
    assert "404" not in codes("/api/sessions", "get") and "413" not in codes("/api/sessions", "get")


def test_an_answered_error_is_the_documented_model(tmp_path: Path) -> None:
    api = Api(tmp_path)
    try:
        bad = api("POST", "/api/sessions", json={"robot": "nope", "arm": "right"})
        assert bad.status_code == 422 and bad.json()["field"] == "robot" and "robot" in bad.json()["detail"]
        missing = api("GET", "/api/sessions/0123456789ab")
        assert missing.status_code == 404 and set(missing.json()) <= {"detail", "field"}
        assert (
            "404"
            in api("GET", "/openapi.json").json()["paths"]["/api/sessions/{session_id}"]["get"]["responses"]
        )
    finally:
        api.close()
