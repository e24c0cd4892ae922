"""The migrations build exactly the schema the models describe, on both databases."""

from __future__ import annotations

import uuid

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import Column, Integer, MetaData, Table, create_engine, inspect

from server.db import Base
from server.migrate import current_revision, upgrade
from tests.server.conftest import pg_admin, pg_url


def _differences(url: str) -> list:
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            context = MigrationContext.configure(connection, opts={"compare_type": True})
            return compare_metadata(context, Base.metadata)
    finally:
        engine.dispose()


def test_sqlite_upgrade_from_empty_matches_the_models(tmp_path):
    url = f"sqlite:///{tmp_path / 'empty.db'}"
    assert current_revision(url) is None
    upgrade(url)
    assert current_revision(url) == "0005"
    assert _differences(url) == []
    tables = set(inspect(create_engine(url)).get_table_names())
    assert {"robots", "deliveries", "trips", "legs", "events", "tunnel_maps"} <= tables


@pytest.mark.postgres
def test_postgres_upgrade_from_empty_matches_the_models():
    name = f"hermes_mig_{uuid.uuid4().hex[:10]}"
    pg_admin(f'CREATE DATABASE "{name}"')
    try:
        upgrade(pg_url(name))
        assert current_revision(pg_url(name)) == "0005"
        assert _differences(pg_url(name)) == []
    finally:
        pg_admin(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def test_the_comparison_does_see_a_difference(tmp_path):
    """A control: a model the migrations do not create is reported."""
    url = f"sqlite:///{tmp_path / 'control.db'}"
    upgrade(url)
    extra = MetaData()
    for table in Base.metadata.tables.values():
        table.to_metadata(extra)
    Table("not_migrated", extra, Column("id", Integer, primary_key=True))
    engine = create_engine(url)
    with engine.connect() as connection:
        diffs = compare_metadata(MigrationContext.configure(connection), extra)
    engine.dispose()
    assert [d[0] for d in diffs] == ["add_table"]


def test_dropping_watch_state_keeps_the_robots(tmp_path):
    """0003 rebuilds SQLite's robots table without the column; the robots are still there."""
    from sqlalchemy import text

    url = f"sqlite:///{tmp_path / 'old.db'}"
    upgrade(url, "0002")
    engine = create_engine(url)
    with engine.begin() as connection:
        connection.execute(
            text(
                "INSERT INTO robots (name, token_hash, created_at, online, docked, watch_state)"
                " VALUES ('r1', 'h', '2026-01-01 00:00:00', 0, 1, 1)"
            )
        )
    upgrade(url)
    with engine.connect() as connection:
        rows = connection.execute(text("SELECT name, docked FROM robots")).all()
    columns = {c["name"] for c in inspect(engine).get_columns("robots")}
    engine.dispose()
    assert rows == [("r1", 1)] and "watch_state" not in columns
