"""`hermes serve`, `hermes migrate`, and the operator commands that create users, keys and robots.

Only argparse and the stdlib are imported here; each command imports the server when it runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

DEFAULT_MAP = "carleton"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the server's commands to the `hermes` parser."""
    _add_serve(subparsers)
    migrate = subparsers.add_parser("migrate", help="upgrade the database schema to the latest")
    _db_option(migrate)
    migrate.add_argument(
        "--map",
        metavar="MAP",
        help="also import this tunnel map (a file, or a shipped map's "
        "name: test-maze, carleton) if none is stored",
    )
    migrate.set_defaults(handler=cmd_migrate)
    _register_create(subparsers, "users", "a staff account", cmd_users_create, password=True)
    _register_create(subparsers, "keys", "an API key for tools", cmd_keys_create)
    _register_create(subparsers, "robots", "a robot and its token", cmd_robots_create, home=True)


def _add_serve(subparsers: argparse._SubParsersAction) -> None:
    serve = subparsers.add_parser(
        "serve",
        help="migrate the database and run the dispatch server",
        description="Migrate the database, import the map if none is "
        "stored, and serve the API (OpenAPI docs at /docs).",
    )
    _db_option(serve)
    serve.add_argument(
        "--map",
        metavar="MAP",
        help="tunnel map to import if none is stored: a file, or a shipped map's name "
        f"(default: the shipped {DEFAULT_MAP!r} map)",
    )
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (%(default)s)")
    serve.add_argument("--port", type=int, default=8000, help="port to listen on (%(default)s)")
    serve.add_argument(
        "--load-dwell",
        type=float,
        metavar="S",
        help="confirm loading automatically after S seconds (simulation)",
    )
    serve.add_argument(
        "--receipt-dwell",
        type=float,
        metavar="S",
        help="confirm receipt automatically after S seconds (simulation)",
    )
    serve.add_argument(
        "--stream-fanout",
        action="store_true",
        help="share the live stream with the other server processes on the same PostgreSQL "
        "database (LISTEN/NOTIFY), for running several behind one address",
    )
    serve.set_defaults(handler=cmd_serve)


def _register_create(subparsers, noun: str, what: str, handler, password=False, home=False):
    group = subparsers.add_parser(noun, help=f"manage {noun}")
    actions = group.add_subparsers(dest="action", metavar="ACTION", required=True)
    create = actions.add_parser("create", help=f"create {what} (its secret is printed once)")
    create.add_argument("name", metavar="NAME")
    _db_option(create)
    create.add_argument("--json", action="store_true", help="print one JSON object")
    if noun != "robots":
        create.add_argument("--admin", action="store_true", help="may create robots, close tunnels")
    if password:
        create.add_argument("--password", metavar="P", help="the password (default: generated)")
    if home:
        create.add_argument("--home", metavar="NODE", help="the dock node it starts at")
    create.set_defaults(handler=handler)


def _db_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--db",
        metavar="URL",
        help="database URL or SQLite file (default: $HERMES_DATABASE_URL, else ./hermes.db)",
    )


def database_url(value: str | None) -> str:
    """The URL from `--db` (a bare path means a SQLite file), else from the settings."""
    if value is None:
        from server.settings import Settings

        return Settings().database_url
    return value if "://" in value else f"sqlite:///{Path(value).expanduser().resolve()}"


def cmd_migrate(args: argparse.Namespace) -> int:
    """Upgrades the schema."""
    from server.migrate import current_revision, upgrade

    url = database_url(args.db)
    upgrade(url)
    print(f"database {_safe(url)} is at revision {current_revision(url)}")
    return _ensure_map(url, args.map) if args.map else 0


def cmd_serve(args: argparse.Namespace) -> int:
    """Migrates, imports the map if needed, and runs uvicorn."""
    import uvicorn

    from server.app import create_app, request_limits
    from server.runtime.http_protocol import uvicorn_options

    url = database_url(args.db)
    if (code := _ensure_map(url, args.map)) != 0:
        return code
    settings = serve_settings(args, url)
    where = f"http://{args.host}:{args.port}" if args.port else f"a free port of {args.host}"
    print(f"serving on {where} (docs at /docs), database {_safe(url)}")
    uvicorn.run(
        create_app(settings),
        host=args.host,
        port=args.port,
        log_level="info",
        **uvicorn_options(request_limits(settings), settings.http_parser),  # heads bounded
    )
    return 0


def serve_settings(args: argparse.Namespace, url: str):
    """The server's settings: the flags given, else the `HERMES_*` environment, else defaults."""
    from server.settings import Settings

    given = {"load_dwell_s": args.load_dwell, "receipt_dwell_s": args.receipt_dwell,
             "stream_fanout": args.stream_fanout or None}
    return Settings(database_url=url, **{k: v for k, v in given.items() if v is not None})


def _ensure_map(url: str, map_file: str | None) -> int:
    """Imports the given (or the shipped campus) map when the database has none."""
    from server.services.errors import Invalid
    from server.services.maps import current_map_key, import_map
    from sim.tunnel_map import map_path

    path = map_path(map_file or DEFAULT_MAP)
    with _open(url) as session:
        if current_map_key(session) is not None:
            return 0
        try:
            data = json.loads(path.read_text())
            row = import_map(session=session, data=data, now=_now(), source=str(path))
        except (OSError, json.JSONDecodeError, Invalid) as exc:
            print(f"hermes serve: cannot import map {path}: {exc}", file=sys.stderr)
            return 1
        print(
            f"imported map {row.name!r} from {path}: {len(row.nodes)} nodes, "
            f"{len(row.tunnels)} tunnels"
        )
    return 0


def cmd_users_create(args: argparse.Namespace) -> int:
    """Creates a staff account."""
    from server.services.staff import create_user

    return _create(
        args,
        lambda s: create_user(
            session=s, name=args.name, password=args.password, admin=args.admin, now=_now()
        ),
        "password",
    )


def cmd_keys_create(args: argparse.Namespace) -> int:
    """Creates an API key."""
    from server.services.staff import create_api_key

    return _create(
        args,
        lambda s: create_api_key(session=s, name=args.name, admin=args.admin, now=_now()),
        "key",
    )


def cmd_robots_create(args: argparse.Namespace) -> int:
    """Creates a robot and its token."""
    from server.services.maps import MapCache
    from server.services.robots import create_robot

    def make(session):
        view = MapCache().view(session) if args.home else None
        return create_robot(session=session, name=args.name, home=args.home, now=_now(), view=view)

    return _create(args, make, "token")


def _create(args: argparse.Namespace, make, secret_name: str) -> int:
    """Runs one create command and prints what it made, with its secret, once."""
    from server.services.errors import DomainError

    with _open(database_url(args.db)) as session:
        try:
            row, secret = make(session)
        except DomainError as exc:
            hint = " (`hermes migrate --map FILE` imports one)" if exc.code == "no_map" else ""
            print(f"hermes {args.command} create: {exc.message}{hint}", file=sys.stderr)
            return 1
        made = {"id": row.id, "name": row.name, secret_name: secret}
        if hasattr(row, "is_admin"):
            made["admin"] = row.is_admin
    if args.json:
        print(json.dumps(made))
    else:
        noun = args.command.rstrip("s")
        print(f"created {noun} {made['name']!r} (id {made['id']})")
        print(f"{secret_name}: {secret}")
        print(f"(the {secret_name} is shown only this once; only its hash is stored)")
    return 0


@contextlib.contextmanager
def _open(url: str):
    """A session on the database, migrated first; the engine is closed afterwards."""
    from server.db import make_engine, make_session_factory
    from server.migrate import upgrade

    upgrade(url)
    engine = make_engine(url, pool_size=1)
    try:
        with make_session_factory(engine)() as session:
            yield session
    finally:
        engine.dispose()


def _now():
    from datetime import UTC, datetime

    return datetime.now(UTC)


def _safe(url: str) -> str:
    """The URL without a password."""
    from sqlalchemy.engine import make_url

    return make_url(url).render_as_string(hide_password=True)
