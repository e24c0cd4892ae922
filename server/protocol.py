"""The robot wire protocol: the bodies robots send and the answers they get (pydantic only).

The robot client imports this module, so it imports nothing else of the server.
"""

from __future__ import annotations

import math
import unicodedata
from typing import Annotated, Any, Literal, get_args

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool, StrictFloat

Instruction = Literal["forward", "l_turn", "r_turn", "u_turn", "dock", "none"]
LegKind = Literal["pickup", "delivery", "return", "reposition"]
RobotEventType = Literal["docked", "undocked", "bumped", "error"]

API_PREFIX = "/api/v1"
MAX_ID = 2**31 - 1  # the largest id a row has on every database (PostgreSQL's INTEGER)
BIDI_CONTROLS = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def _plain(text: str) -> str:
    """Refuses NUL, the other control characters and the bidi overrides in one line of text."""
    for char in text:
        if char in BIDI_CONTROLS or unicodedata.category(char) == "Cc":
            raise ValueError(f"must not contain the control character U+{ord(char):04X}")
    return text


def _visible(text: str) -> str:
    """Refuses a name with no visible character (empty, or only spaces)."""
    if not text.strip():
        raise ValueError("must have a visible character")
    return text


def _no_nul(text: str) -> str:
    """Refuses a NUL byte (no database column keeps one); other text is kept as sent."""
    if "\x00" in text:
        raise ValueError("must not contain a NUL character")
    return text


PlainText = Annotated[str, AfterValidator(_plain)]  # one line, as a person would type it
Name = Annotated[str, AfterValidator(_plain), AfterValidator(_visible)]
FreeText = Annotated[str, AfterValidator(_no_nul)]  # a note or detail: newlines allowed
Number = Annotated[StrictFloat, Field(allow_inf_nan=False)]  # a JSON number, finite


def bounded(text_type: Any, max_length: int) -> Any:
    """`text_type` (PlainText, Name, FreeText) of at most `max_length` characters, its length
    checked before its validators, so that an optional field's error speaks of characters."""
    base, *validators = get_args(text_type)
    return Annotated[base, Field(max_length=max_length), *validators]


class _Body(BaseModel):
    """A request body: unknown fields are refused, so typos do not pass silently."""

    model_config = ConfigDict(extra="forbid")


class TripRequest(_Body):
    """`POST /robots/{id}/request_trip`: an empty object."""


class LegInfo(BaseModel):
    """The leg a robot should drive now: what for, and to which node."""

    kind: LegKind
    to: str


class TripStart(BaseModel):
    """Start (or keep driving) this leg of this trip."""

    instruction: Literal["start"] = "start"
    trip_id: str
    leg: LegInfo


class DockWait(BaseModel):
    """Why a robot waits where it is: the dock its next leg goes to is held by another robot."""

    dock: str = Field(description="the dock the next leg goes to, held by another robot")
    kind: LegKind = Field(description="the kind of the leg that waits")
    trip_id: str


class TripNone(BaseModel):
    """No leg to drive now; ask again after `retry_after_s` seconds. With `wait`, the next leg
    is ready but its dock is held: stay docked where you are and ask again."""

    instruction: Literal["none"] = "none"
    retry_after_s: float
    wait: DockWait | None = Field(
        default=None, description="present when the next leg waits for its dock to be free"
    )


TripAnswer = Annotated[TripStart | TripNone, Field(discriminator="instruction")]


class BeaconReport(_Body):
    """`POST /robots/{id}/beacon`: the robot's closest beacon changed."""

    beacon: Name = Field(min_length=1, max_length=100)
    rssi_dbm: Annotated[Number, Field(ge=-150.0, le=30.0)] | None = None


class BeaconAnswer(BaseModel):
    """What to do at the intersection of that beacon."""

    instruction: Instruction
    node: str
    next: str | None
    trip_id: str | None


class Pose(BaseModel):
    """The body's own pose estimate: metres east and north, yaw in radians from east."""

    x: Number = Field(ge=-1e6, le=1e6)
    y: Number = Field(ge=-1e6, le=1e6)
    yaw: Number = Field(ge=-2 * math.pi, le=2 * math.pi)


class Mind(_Body):
    """A compact summary of the robot's BDI agent: its layer, intentions and their beliefs."""

    layer: str | None = Field(default=None, max_length=50, description="the BDI layer it is in")
    intentions: list[Annotated[str, Field(max_length=200)]] = Field(
        default_factory=list, max_length=12, description="its intentions, the focused one first"
    )
    beliefs: list[Annotated[str, Field(max_length=200)]] = Field(
        default_factory=list, max_length=32, description="the beliefs that drive them"
    )


class StateReport(_Body):
    """`POST /robots/{id}/state`: the latest state; also the heartbeat."""

    layer: PlainText = Field(max_length=50)
    battery: Number = Field(ge=0.0, le=1.0)
    docked: StrictBool
    last_beacon: bounded(Name, 100) | None = None
    pose: Pose | None = None
    mind: Mind | None = Field(default=None, description="optional: kept in the event log")


class RobotEventReport(_Body):
    """`POST /robots/{id}/events`: something happened to the body."""

    type: RobotEventType
    node: bounded(Name, 100) | None = None
    detail: FreeText = Field(default="", max_length=2000)


class Ok(BaseModel):
    """The answer to a report."""

    ok: bool = True


class ErrorDetail(BaseModel):
    """What was wrong with a request: a code, a message and the field concerned."""

    code: str
    message: str
    field: str | None = None


class ErrorBody(BaseModel):
    """The body of every 4xx answer."""

    error: ErrorDetail


def robot_path(robot_id: int | str, call: str) -> str:
    """The path of one robot call, e.g. `/api/v1/robots/3/beacon`."""
    return f"{API_PREFIX}/robots/{robot_id}/{call}"
