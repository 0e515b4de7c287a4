"""initial schema: strata, adjacencies, states, state_members, state_adjacencies, build_info

Revision ID: 0001
Revises: 
Create Date: 2026-12-13 21:54:01.260932
"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


revision: str = '0001'
down_revision: Union[str, None] = None
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    op.create_table('build_info',
    sa.Column('key', sa.String(length=64), nullable=False),
    sa.Column('value', sa.Text(), nullable=False),
    sa.PrimaryKeyConstraint('key', name=op.f('pk_build_info'))
    )
    op.create_table('states',
    sa.Column('id', sa.Integer(), autoincrement=False, nullable=False),
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('kind', sa.String(length=32), nullable=False),
    sa.Column('label', sa.BigInteger(), nullable=False),
    sa.Column('label_signs', sa.String(length=56), nullable=False),
    sa.Column('size', sa.Integer(), nullable=False),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_states')),
    sa.UniqueConstraint('n', 'kind', 'label', name=op.f('uq_states_n_kind_label'))
    )
    op.create_table('strata',
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('code', sa.BigInteger(), nullable=False),
    sa.Column('signs', sa.String(length=56), nullable=False),
    sa.Column('minus_count', sa.SmallInteger(), nullable=False),
    sa.Column('degree', sa.Integer(), nullable=False),
    sa.Column('witness', sa.Text(), nullable=False),
    sa.PrimaryKeyConstraint('n', 'code', name=op.f('pk_strata'))
    )
    op.create_table('adjacencies',
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('code_a', sa.BigInteger(), nullable=False),
    sa.Column('code_b', sa.BigInteger(), nullable=False),
    sa.Column('triple_pos', sa.SmallInteger(), nullable=False),
    sa.Column('triple', sa.String(length=16), nullable=False),
    sa.Column('middle', sa.SmallInteger(), nullable=False),
    sa.Column('wall_witness', sa.Text(), nullable=False),
    sa.ForeignKeyConstraint(['n', 'code_a'], ['strata.n', 'strata.code'], name=op.f('fk_adjacencies_n_code_a_strata')),
    sa.ForeignKeyConstraint(['n', 'code_b'], ['strata.n', 'strata.code'], name=op.f('fk_adjacencies_n_code_b_strata')),
    sa.PrimaryKeyConstraint('n', 'code_a', 'code_b', name=op.f('pk_adjacencies'))
    )
    with op.batch_alter_table('adjacencies', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_adjacencies_n_code_b'), ['n', 'code_b'], unique=False)

    op.create_table('state_adjacencies',
    sa.Column('state_a', sa.Integer(), autoincrement=False, nullable=False),
    sa.Column('state_b', sa.Integer(), autoincrement=False, nullable=False),
    sa.Column('count', sa.Integer(), nullable=False),
    sa.ForeignKeyConstraint(['state_a'], ['states.id'], name=op.f('fk_state_adjacencies_state_a_states')),
    sa.ForeignKeyConstraint(['state_b'], ['states.id'], name=op.f('fk_state_adjacencies_state_b_states')),
    sa.PrimaryKeyConstraint('state_a', 'state_b', name=op.f('pk_state_adjacencies'))
    )
    with op.batch_alter_table('state_adjacencies', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_state_adjacencies_state_b'), ['state_b'], unique=False)

    op.create_table('state_members',
    sa.Column('state_id', sa.Integer(), nullable=False),
    sa.Column('n', sa.SmallInteger(), nullable=False),
    sa.Column('code', sa.BigInteger(), nullable=False),
    sa.ForeignKeyConstraint(['n', 'code'], ['strata.n', 'strata.code'], name=op.f('fk_state_members_n_code_strata')),
    sa.ForeignKeyConstraint(['state_id'], ['states.id'], name=op.f('fk_state_members_state_id_states')),
    sa.PrimaryKeyConstraint('state_id', 'n', 'code', name=op.f('pk_state_members'))
    )
    with op.batch_alter_table('state_members', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_state_members_n_code'), ['n', 'code'], unique=False)



def downgrade() -> None:
    with op.batch_alter_table('state_members', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_state_members_n_code'))

    op.drop_table('state_members')
    with op.batch_alter_table('state_adjacencies', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_state_adjacencies_state_b'))

    op.drop_table('state_adjacencies')
    with op.batch_alter_table('adjacencies', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_adjacencies_n_code_b'))

    op.drop_table('adjacencies')
    op.drop_table('strata')
    op.drop_table('states')
    op.drop_table('build_info')
