"""A trip may carry no delivery: a repositioning trip moves an idle robot out of another's way.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-16 19:30:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0005"
down_revision = "0004"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Applies this revision."""
    with op.batch_alter_table("trips", schema=None) as batch_op:
        batch_op.alter_column("delivery_id", existing_type=sa.Integer(), nullable=True)


def downgrade() -> None:
    """Reverts this revision (repositioning trips, which carry no delivery, are deleted)."""
    op.execute("DELETE FROM legs WHERE trip_id IN (SELECT id FROM trips WHERE delivery_id IS NULL)")
    op.execute("DELETE FROM trips WHERE delivery_id IS NULL")
    with op.batch_alter_table("trips", schema=None) as batch_op:
        batch_op.alter_column("delivery_id", existing_type=sa.Integer(), nullable=False)
