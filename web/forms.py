"""Forms checked by the server's own request models, their errors set beside each field."""

from __future__ import annotations

from typing import TypeVar

from pydantic import BaseModel, ValidationError

from server.services.errors import DomainError

M = TypeVar("M", bound=BaseModel)


def parse(model: type[M], data: dict[str, object]) -> tuple[M | None, dict[str, str]]:
    """The model built from the form, or None and each field's first error."""
    try:
        return model(**data), {}
    except ValidationError as exc:
        errors: dict[str, str] = {}
        for error in exc.errors():
            name = str(error["loc"][0]) if error["loc"] else "form"
            errors.setdefault(name, message(error))
        return None, errors


def message(error: dict) -> str:
    """A pydantic error as a person reads it beside the field."""
    if error["type"] in ("missing", "string_too_short") and error.get("ctx", {}).get(
        "min_length", 1
    ) == 1:
        return "Required."
    if error["type"] == "literal_error":
        return f"Choose one of {error['ctx']['expected']}."
    text = str(error["msg"])
    return text[0].upper() + text[1:] + ("" if text.endswith(".") else ".")


def domain_error(exc: DomainError, default_field: str = "form") -> dict[str, str]:
    """A service's refusal as the error of the field it names."""
    text = exc.message[0].upper() + exc.message[1:]
    return {exc.field or default_field: text + ("" if text.endswith(".") else ".")}
