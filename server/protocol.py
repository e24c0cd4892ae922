"""The robot wire protocol: the bodies robots send and the answers they get (pydantic only).

The robot client imports this module, so it imports nothing else of the server.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

Instruction = Literal["forward", "l_turn", "r_turn", "u_turn", "dock", "none"]
LegKind = Literal["pickup", "delivery", "return"]
RobotEventType = Literal["docked", "undocked", "bumped", "error"]

API_PREFIX = "/api/v1"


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


class TripNone(BaseModel):
    """No leg to drive now; ask again after `retry_after_s` seconds."""

    instruction: Literal["none"] = "none"
    retry_after_s: float


TripAnswer = Annotated[TripStart | TripNone, Field(discriminator="instruction")]


class BeaconReport(_Body):
    """`POST /robots/{id}/beacon`: the robot's closest beacon changed."""

    beacon: str = Field(min_length=1, max_length=100)
    rssi_dbm: float | None = None


class BeaconAnswer(BaseModel):
    """What to do at the intersection of that beacon."""

    instruction: Instruction
    node: str
    next: str | None
    trip_id: str | None


class Pose(BaseModel):
    """The body's own pose estimate: metres east and north, yaw in radians from east."""

    x: float
    y: float
    yaw: float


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

    layer: str = Field(max_length=50)
    battery: float = Field(ge=0.0, le=1.0)
    docked: bool
    last_beacon: str | None = Field(default=None, max_length=100)
    pose: Pose | None = None
    mind: Mind | None = Field(default=None, description="optional: kept in the event log")


class RobotEventReport(_Body):
    """`POST /robots/{id}/events`: something happened to the body."""

    type: RobotEventType
    node: str | None = Field(default=None, max_length=100)
    detail: str = Field(default="", max_length=2000)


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
