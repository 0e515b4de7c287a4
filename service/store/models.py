"""The store's schema: SQLAlchemy 2 declarative models, owned by the Alembic migrations.

One row per stratum, per certified adjacency, per state and per state membership, plus a
``build_info`` key/value table that the build writes last. Codes are the core's bit codes
(``service.core.geometry.signs``: the ``-`` signs as a bit mask, first sign most significant); point
labels in ``triple`` and ``middle`` are 1-based, as on the wire. Witnesses are JSON text
``[[x, y], ...]`` of integers, one pair per point p1..pn.

A stratification whose witnesses are held per orbit (n = 7 by default) is stored compactly instead of one row per
stratum, adjacency and membership: one witness per S_n orbit of strata (``orbit_witnesses``)
and of walls (``wall_witnesses``), and the per-stratum and per-edge columns as binary numpy
arrays (``arrays``: codes, each stratum's orbit and group element, the edges, the state
labels). A stratum's witness is its orbit's witness relabelled by its group element; an
edge's, its wall orbit's witness relabelled by the group element of its first stratum.

``SCHEMA_VERSION`` is the Alembic head revision the models correspond to; a test checks that
``alembic upgrade head`` produces exactly these tables.
"""

from __future__ import annotations

from sqlalchemy import (
    BigInteger,
    ForeignKeyConstraint,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    SmallInteger,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

__all__ = [
    "SCHEMA_VERSION",
    "NAMING_CONVENTION",
    "Base",
    "metadata",
    "Stratum",
    "Adjacency",
    "State",
    "StateMember",
    "StateAdjacency",
    "BuildInfo",
    "OrbitWitness",
    "WallWitness",
    "ArrayBlob",
    "CONTENT_TABLES",
    "REQUIRED_INFO_KEYS",
]

#: the Alembic revision (migrations/versions) that creates exactly this schema
SCHEMA_VERSION = "0002"

NAMING_CONVENTION = {
    "ix": "ix_%(table_name)s_%(column_0_N_name)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_N_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)


metadata = Base.metadata


class Stratum(Base):
    """A stratum of Conf_n(R^2): its sign vector and an integer configuration realising it."""

    __tablename__ = "strata"

    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    code: Mapped[int] = mapped_column(BigInteger, primary_key=True)
    signs: Mapped[str] = mapped_column(String(56))
    minus_count: Mapped[int] = mapped_column(SmallInteger)
    degree: Mapped[int] = mapped_column(Integer)
    witness: Mapped[str] = mapped_column(Text)


class Adjacency(Base):
    """Two strata separated by one wall, code_a < code_b, with a configuration on the wall."""

    __tablename__ = "adjacencies"
    __table_args__ = (
        ForeignKeyConstraint(["n", "code_a"], ["strata.n", "strata.code"]),
        ForeignKeyConstraint(["n", "code_b"], ["strata.n", "strata.code"]),
        Index(None, "n", "code_b"),
    )

    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    code_a: Mapped[int] = mapped_column(BigInteger, primary_key=True)
    code_b: Mapped[int] = mapped_column(BigInteger, primary_key=True)
    #: 0-based position of the crossed triple in the sign vector
    triple_pos: Mapped[int] = mapped_column(SmallInteger)
    #: the crossed triple, 1-based labels "i,j,k" with i < j < k
    triple: Mapped[str] = mapped_column(String(16))
    #: the 1-based label of the point lying between the other two on the wall
    middle: Mapped[int] = mapped_column(SmallInteger)
    wall_witness: Mapped[str] = mapped_column(Text)


class State(Base):
    """A state of one kind: a set of strata, labelled by its lowest member's code."""

    __tablename__ = "states"
    __table_args__ = (UniqueConstraint("n", "kind", "label"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    n: Mapped[int] = mapped_column(SmallInteger)
    kind: Mapped[str] = mapped_column(String(32))
    label: Mapped[int] = mapped_column(BigInteger)
    label_signs: Mapped[str] = mapped_column(String(56))
    size: Mapped[int] = mapped_column(Integer)


class StateMember(Base):
    """Membership of a stratum in a state (each stratum is in exactly one state per kind)."""

    __tablename__ = "state_members"
    __table_args__ = (
        ForeignKeyConstraint(["state_id"], ["states.id"]),
        ForeignKeyConstraint(["n", "code"], ["strata.n", "strata.code"]),
        Index(None, "n", "code"),
    )

    state_id: Mapped[int] = mapped_column(Integer, primary_key=True)
    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    code: Mapped[int] = mapped_column(BigInteger, primary_key=True)


class StateAdjacency(Base):
    """Two states (state_a <= state_b, same n and kind) with ``count`` stratum adjacencies
    between their members; state_a == state_b is a self-loop."""

    __tablename__ = "state_adjacencies"
    __table_args__ = (
        ForeignKeyConstraint(["state_a"], ["states.id"]),
        ForeignKeyConstraint(["state_b"], ["states.id"]),
        Index(None, "state_b"),
    )

    state_a: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    state_b: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    count: Mapped[int] = mapped_column(Integer)


class BuildInfo(Base):
    """Facts about the build, one JSON value per key; written last, in the same transaction."""

    __tablename__ = "build_info"

    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    value: Mapped[str] = mapped_column(Text)


class OrbitWitness(Base):
    """The witness of one S_n orbit of strata, realising its representative (lowest code)."""

    __tablename__ = "orbit_witnesses"

    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    #: 0-based orbit number, ascending with rep_code
    orbit: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    rep_code: Mapped[int] = mapped_column(BigInteger)
    witness: Mapped[str] = mapped_column(Text)


class WallWitness(Base):
    """The wall witness of one orbit of adjacencies, in an orbit representative's labelling:
    exactly the triple at ``triple_pos`` collinear, ``middle`` (1-based) between the other two."""

    __tablename__ = "wall_witnesses"

    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    wall: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    triple_pos: Mapped[int] = mapped_column(SmallInteger)
    middle: Mapped[int] = mapped_column(SmallInteger)
    witness: Mapped[str] = mapped_column(Text)


class ArrayBlob(Base):
    """One numpy array of a compact stratification: raw little-endian bytes, C order."""

    __tablename__ = "arrays"

    __table_args__ = (UniqueConstraint("n", "name"),)

    n: Mapped[int] = mapped_column(SmallInteger, primary_key=True)
    #: position in the canonical order (a number, so that no collation decides the order)
    idx: Mapped[int] = mapped_column(SmallInteger, primary_key=True, autoincrement=False)
    name: Mapped[str] = mapped_column(String(64))
    dtype: Mapped[str] = mapped_column(String(16))
    #: the shape as comma-separated integers
    shape: Mapped[str] = mapped_column(String(64))
    data: Mapped[bytes] = mapped_column(LargeBinary)


#: tables covered by the content sha256, each with its canonical (primary key) order
CONTENT_TABLES: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
    ("strata", ("n", "code", "signs", "minus_count", "degree", "witness"), ("n", "code")),
    (
        "adjacencies",
        ("n", "code_a", "code_b", "triple_pos", "triple", "middle", "wall_witness"),
        ("n", "code_a", "code_b"),
    ),
    ("states", ("id", "n", "kind", "label", "label_signs", "size"), ("id",)),
    ("state_members", ("state_id", "n", "code"), ("state_id", "n", "code")),
    ("state_adjacencies", ("state_a", "state_b", "count"), ("state_a", "state_b")),
    ("orbit_witnesses", ("n", "orbit", "rep_code", "witness"), ("n", "orbit")),
    ("wall_witnesses", ("n", "wall", "triple_pos", "middle", "witness"), ("n", "wall")),
    ("arrays", ("n", "idx", "name", "dtype", "shape", "data"), ("n", "idx")),
]

#: every key of a complete build_info ("complete" is written last, in the same transaction)
REQUIRED_INFO_KEYS = (
    "schema_version",
    "code_version",
    "parameters",
    "counts",
    "timings",
    "content_sha256",
    "built_at",
    "paper_table1",
    "paper_table2",
    "table1",
    "table2",
    "extra",
    "paper_missed",
    "complete",
)
