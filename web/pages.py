"""The staff pages on the dispatch server's app: templates, static files, and their routers.

`install(app)` is the one hook the server calls; everything else of the pages lives in `web/`.
"""

from __future__ import annotations

import html
import os
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import quote

from fastapi import Depends, FastAPI, Request
from fastapi.responses import HTMLResponse, Response
from fastapi.staticfiles import StaticFiles
from fastapi.templating import Jinja2Templates

from server.db import SessionDep
from server.schemas import Principal
from web import adapter, csrf
from web.text import event_value, user_text, visible

HERE = Path(__file__).resolve().parent
VIEW3D_URL = "http://127.0.0.1:8080/"  # `hermes view`'s default address
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
    "style-src 'self'; script-src 'self'; frame-ancestors 'none'; form-action 'self'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "same-origin",
    "Cache-Control": "no-store",
}

templates = Jinja2Templates(directory=str(HERE / "templates"))
templates.env.filters["user"] = user_text
templates.env.filters["visible"] = visible
templates.env.filters["event_value"] = event_value
templates.env.globals["csrf_field"] = csrf.FIELD


class SignInNeeded(Exception):
    """A page that needs a signed-in user was asked for without one."""


def install(app: FastAPI, view3d_url: str | None = None) -> None:
    """Adds the pages, their static files and their error handling to the server's app."""
    from web import routes_auth, routes_deliveries, routes_fleet

    app.state.view3d_url = view3d_url or os.environ.get("HERMES_VIEW_URL", VIEW3D_URL)
    app.mount("/static", StaticFiles(directory=str(HERE / "static")), name="static")
    for module in (routes_auth, routes_deliveries, routes_fleet):
        app.include_router(module.router)
    app.add_exception_handler(SignInNeeded, _to_sign_in)
    app.add_exception_handler(csrf.CsrfRefused, _csrf_refused)


def current_user(request: Request, session: SessionDep) -> Principal:
    """The signed-in staff member; without one, the page sends the browser to sign in."""
    principal = adapter.signed_in(request, session)
    if principal is None:
        raise SignInNeeded()
    request.state.user = principal
    return principal


UserDep = Annotated[Principal, Depends(current_user)]


def render(request: Request, template: str, code: int = 200, **context: Any) -> HTMLResponse:
    """A page from its template, with the user, the form token and the 3D view's address."""
    context.setdefault("user", getattr(request.state, "user", None))
    context["csrf_token"] = csrf.form_token(request)
    context["view3d_url"] = request.app.state.view3d_url
    response = templates.TemplateResponse(request, template, context, status_code=code)
    csrf.keep_presession(request, response)
    response.headers.update(SECURITY_HEADERS)
    return response


def see_other(url: str) -> HTMLResponse:
    """The answer to a form that worked: go to this page (303, so a reload does not repost),
    with a link to it for a client that does not follow redirects."""
    link = html.escape(url, quote=True)
    body = f'<!doctype html><title>See other</title><p><a href="{link}">Continue</a></p>'
    return HTMLResponse(body, status_code=303, headers={"location": url})


async def checked_form(request: Request) -> dict[str, str]:
    """The posted form's fields, once its CSRF token is checked (CsrfRefused otherwise)."""
    form = await request.form()
    fields = {k: v for k, v in form.items() if isinstance(v, str)}
    csrf.check(request, fields.pop(csrf.FIELD, None))
    return fields


FormDep = Annotated[dict[str, str], Depends(checked_form)]


def not_found(request: Request, message: str) -> HTMLResponse:
    """A 404 page saying what was not found."""
    return render(request, "error.html", code=404, title="Not found", message=message)


async def _to_sign_in(request: Request, _exc: Exception) -> Response:
    target = request.url.path + (f"?{request.url.query}" if request.url.query else "")
    return see_other(f"/signin?next={quote(target)}")


async def _csrf_refused(request: Request, _exc: Exception) -> Response:
    return render(
        request, "error.html", code=403, title="Form expired",
        message="This form was not sent from this browser's session (it may have expired). "
        "Go back, reload the page and send it again.",
    )

