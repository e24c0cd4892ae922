"""`Idempotency-Key` on a submission: the key a caller sent, the delivery it made, and a retry
with it answered by that delivery (a different request under the same key is refused)."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from datetime import datetime

from pydantic import BaseModel
from sqlalchemy.orm import Session

from server.models import Delivery, DeliveryRequestKey
from server.services.errors import Conflict
from server.store import deliveries as store


@dataclass(frozen=True)
class RequestKey:
    """One caller's key for one request."""

    caller: str  # "user:3", "api_key:7": keys of different callers never meet
    key: str

    def earlier(self, session: Session, request: BaseModel) -> int | None:
        """The delivery this key made already, if any (409 if it was for another request)."""
        row = store.request_key(session, self.caller, self.key)
        if row is None:
            return None
        if row.request_hash != _digest(request):
            raise Conflict("this Idempotency-Key was sent with another request",
                           field="Idempotency-Key", code="idempotency_key_reused")  # fmt: skip
        return row.delivery_id

    def keep(self, session: Session, request: BaseModel, delivery: Delivery, now: datetime) -> None:
        """Remembers the key with the delivery it made (committed with it)."""
        row = DeliveryRequestKey(caller=self.caller, key=self.key, request_hash=_digest(request),
                                 delivery_id=delivery.id, created_at=now)  # fmt: skip
        store.keep_request_key(session, row)


def _digest(request: BaseModel) -> str:
    return hashlib.sha256(request.model_dump_json().encode()).hexdigest()
