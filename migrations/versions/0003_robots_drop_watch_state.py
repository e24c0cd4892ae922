"""Robots lose `watch_state`: every report takes the same path, so nothing routes them.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-16 16:00:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Applies this revision."""
    with op.batch_alter_table("robots", schema=None) as batch_op:
        batch_op.drop_column("watch_state")


def downgrade() -> None:
    """Reverts this revision."""
    with op.batch_alter_table("robots", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("watch_state", sa.Boolean(), server_default="0", nullable=False)
        )
