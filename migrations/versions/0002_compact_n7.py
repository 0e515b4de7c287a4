"""compact stratifications (n >= 7): orbit_witnesses, wall_witnesses, arrays

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-14 16:00:00
"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


revision: str = '0002'
down_revision: Union[str, None] = '0001'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    op.create_table('orbit_witnesses',
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('orbit', sa.Integer(), autoincrement=False, nullable=False),
    sa.Column('rep_code', sa.BigInteger(), nullable=False),
    sa.Column('witness', sa.Text(), nullable=False),
    sa.PrimaryKeyConstraint('n', 'orbit', name=op.f('pk_orbit_witnesses'))
    )
    op.create_table('wall_witnesses',
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('wall', sa.Integer(), autoincrement=False, nullable=False),
    sa.Column('triple_pos', sa.SmallInteger(), nullable=False),
    sa.Column('middle', sa.SmallInteger(), nullable=False),
    sa.Column('witness', sa.Text(), nullable=False),
    sa.PrimaryKeyConstraint('n', 'wall', name=op.f('pk_wall_witnesses'))
    )
    op.create_table('arrays',
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('idx', sa.SmallInteger(), autoincrement=False, nullable=False),
    sa.Column('name', sa.String(length=64), nullable=False),
    sa.Column('dtype', sa.String(length=16), nullable=False),
    sa.Column('shape', sa.String(length=64), nullable=False),
    sa.Column('data', sa.LargeBinary(), nullable=False),
    sa.PrimaryKeyConstraint('n', 'idx', name=op.f('pk_arrays')),
    sa.UniqueConstraint('n', 'name', name=op.f('uq_arrays_n_name'))
    )


def downgrade() -> None:
    op.drop_table('arrays')
    op.drop_table('wall_witnesses')
    op.drop_table('orbit_witnesses')
