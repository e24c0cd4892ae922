"""Signing staff in and out of the pages, and the front page."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request

from server.db import SessionDep
from server.schemas import Login
from web import adapter, forms
from web.pages import FormDep, render, see_other

router = APIRouter(include_in_schema=False)


def safe_next(target: str | None) -> str:
    """Where to go after signing in: a path of this site only, else the deliveries."""
    if not target or not target.startswith("/") or target.startswith("//") or "\\" in target:
        return "/deliveries"
    return target


@router.get("/")
def front(request: Request, session: SessionDep):
    """The front page: the sign-in form itself (200) for a visitor, the deliveries for staff
    signed in."""
    if adapter.signed_in(request, session):
        return see_other("/deliveries")
    return sign_in_form(request, session, next="/deliveries")


@router.get("/signin")
def sign_in_form(
    request: Request, session: SessionDep, next: Annotated[str | None, Query()] = None
):
    """The sign-in form."""
    return render(request, "signin.html", title="Sign in", next=safe_next(next), errors={},
                  name="", user=adapter.signed_in(request, session))


@router.post("/signin")
def sign_in(request: Request, form: FormDep, session: SessionDep):
    """Checks the name and password; on success, sets the session cookie and goes on."""
    target, name = safe_next(form.get("next")), form.get("name", "").strip()
    login, errors = forms.parse(Login, {"name": name, "password": form.get("password", "")})
    if login is not None:
        try:
            token = adapter.sign_in(request, session, login.name, login.password)
        except adapter.DomainError as exc:
            errors = forms.domain_error(exc, "password")
    if errors:
        status = 422 if login is None else 401
        return render(request, "signin.html", code=status, title="Sign in", next=target,
                      errors=errors, name=name)
    response = see_other(target)
    adapter.set_session_cookie(request, response, token)
    return response


@router.post("/signout")
def sign_out(request: Request, _form: FormDep, session: SessionDep):
    """Ends the session and returns to the sign-in form."""
    response = see_other("/signin")
    adapter.sign_out(request, session, response)
    return response
