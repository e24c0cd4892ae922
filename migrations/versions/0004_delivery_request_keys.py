"""Deliveries keep the `Idempotency-Key` they were submitted with, so a retry is not a second one.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-16 17:15:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

import server.db

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Applies this revision."""
    op.create_table(
        "delivery_request_keys",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("caller", sa.String(length=40), nullable=False),
        sa.Column("key", sa.String(length=200), nullable=False),
        sa.Column("request_hash", sa.String(length=64), nullable=False),
        sa.Column("delivery_id", sa.Integer(), nullable=False),
        sa.Column("created_at", server.db.UTCDateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["delivery_id"],
            ["deliveries.id"],
            name=op.f("fk_delivery_request_keys_delivery_id_deliveries"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_delivery_request_keys")),
        sa.UniqueConstraint("caller", "key", name=op.f("uq_delivery_request_keys_caller")),
    )


def downgrade() -> None:
    """Reverts this revision."""
    op.drop_table("delivery_request_keys")
