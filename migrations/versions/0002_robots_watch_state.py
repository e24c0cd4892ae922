"""Robots get `watch_state`: whether their state reports need the full path.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13 17:24:27.528259
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Applies this revision."""
    with op.batch_alter_table("robots", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("watch_state", sa.Boolean(), server_default="0", nullable=False)
        )


def downgrade() -> None:
    """Reverts this revision."""
    with op.batch_alter_table("robots", schema=None) as batch_op:
        batch_op.drop_column("watch_state")
