"""CSRF protection for every form of the pages: a token bound to the browser's secret.

Signed in, the secret is the session cookie (HttpOnly, so a page on another site can neither
read it nor derive the token); before signing in, a random cookie of its own stands in for it.
Every form carries the token in a hidden field, and every POST is refused without the match.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets

from fastapi import Request, Response

from web import adapter

PRE_SESSION_COOKIE = "hermes_presession"
FIELD = "csrf_token"


class CsrfRefused(Exception):
    """A form posted without the token of this browser's session."""


def browser_secret(request: Request) -> str | None:
    """The secret the token is bound to: the session cookie, else the pre-session cookie."""
    return adapter.session_token(request) or request.cookies.get(PRE_SESSION_COOKIE)


def token_for(secret: str) -> str:
    """The form token of one browser secret."""
    return hmac.new(secret.encode(), b"hermes-csrf-v1", hashlib.sha256).hexdigest()


def form_token(request: Request) -> str:
    """The token for this page's forms; without any secret yet, sets a pre-session cookie."""
    secret = browser_secret(request)
    if secret is None:
        secret = secrets.token_urlsafe(32)
        request.state.new_presession = secret
    return token_for(secret)


def keep_presession(request: Request, response: Response) -> None:
    """Sends the pre-session cookie chosen while rendering, if one was."""
    secret = getattr(request.state, "new_presession", None)
    if secret is not None:
        response.set_cookie(PRE_SESSION_COOKIE, secret, httponly=True, samesite="strict")


def check(request: Request, submitted: str | None) -> None:
    """Refuses a form whose token does not match this browser's secret."""
    secret = browser_secret(request)
    if not secret or not submitted or not hmac.compare_digest(token_for(secret), submitted):
        raise CsrfRefused()
