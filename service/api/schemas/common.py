"""Request and response bodies of the API (pydantic), strict at the edge.

Numbers are strict: a boolean or a string is never a number, NaN and infinity are refused, and
an integer coordinate must satisfy |x| <= 2**53 so that it is represented exactly. Every list of
points has rows of one length (2 or 3). Counts beyond the documented limits are 413, checked by
the operations (``service.ops.Limits``), not here, so that they are not reported as 422.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

__all__ = [
    "Coord",
    "StrictInt",
    "Point",
    "Row",
    "Signs",
    "SignsOut",
    "Kind",
    "KindOut",
    "StatesMap",
    "SIGNS_PATTERN",
    "CLASSIFY_SIGNS_PATTERN",
    "KIND_PATTERN",
    "Normal",
    "Up",
    "RowFormat",
    "Tolerance",
    "Strict",
    "InPlane",
    "same_dim",
    "check_rows",
    "ROW_LENGTHS",
    "exactly_one_of",
    "finite_number",
    "POINT_SHAPE",
    "XYZW_HINT",
]

_EXACT_INT = 2**53


def finite_number(noun: str, article: bool = True):
    """The validator of a finite number called ``noun`` in its messages (each numeric field has
    its own: a bad `tolerance` is not called a coordinate)."""
    what = (("an " if noun[0] in "aeiou" else "a ") + noun) if article else noun

    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{what} is a number (not a boolean or a string)")
        if isinstance(v, int):
            if abs(v) > _EXACT_INT:
                raise ValueError(f"an integer {noun} must have |x| <= 2**53 to be represented exactly")
            return float(v)
        if not math.isfinite(v):
            raise ValueError(f"{what} must be finite (no NaN or infinity)")
        return v

    return check


_coord = finite_number("coordinate")

POINT_SHAPE = "a point is [x, y] or [x, y, z]"
XYZW_HINT = 'for rows of 4 numbers (x, y, z, w: SoftGym particles) pass "row_format": "xyzw"'


def _point(v: Any) -> Any:
    """A point is a list of 2 or 3 numbers: say so for an object, a scalar or another length."""
    if isinstance(v, dict):
        raise ValueError(f'{POINT_SHAPE}, not an object: write {{"x": 1, "y": 2}} as [1, 2]')
    if not isinstance(v, (list, tuple)):
        kind = "null" if v is None else "a boolean" if isinstance(v, bool) else "a string" if isinstance(v, str) else "a number"
        raise ValueError(f"{POINT_SHAPE}; got {kind}")
    if len(v) == 4:
        raise ValueError(f"{POINT_SHAPE}; {XYZW_HINT}")
    if len(v) not in (2, 3):
        raise ValueError(f"{POINT_SHAPE}; got {len(v)} number{'s' if len(v) != 1 else ''}")
    return v


def _row(v: Any) -> Any:
    """A row is a point, or [x, y, z, w] (checked against `row_format` by :func:`check_rows`)."""
    if isinstance(v, (list, tuple)) and len(v) == 4:
        return v
    if isinstance(v, (list, tuple)) and len(v) not in (2, 3):
        raise ValueError(f'{POINT_SHAPE} (or [x, y, z, w] with "row_format": "xyzw"); got {len(v)} number{"s" if len(v) != 1 else ""}')
    return _point(v)


def _strict_int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError("an integer is required (not a boolean, float or string)")
    return v


Coord = Annotated[float, BeforeValidator(_coord)]
StrictInt = Annotated[int, BeforeValidator(_strict_int)]
Point = Annotated[
    list[Coord], Field(min_length=2, max_length=3, description="[x, y] or [x, y, z]"), BeforeValidator(_point)
]
# Patterns documented in the schema (generated clients and schemathesis see them); the routes
# check the values themselves, so that a malformed vector is the specific `invalid-signs` and an
# unknown kind lists the kinds of that n.
SIGNS_PATTERN = r"^[+-]+$"
CLASSIFY_SIGNS_PATTERN = r"^[+0?-]+$"
KIND_PATTERN = r"^(sn|sigma|cyclic|gamma_(mn|nm)_[1-9][0-9]?)$"
KIND_TEXT = "a state kind: sn, sigma, cyclic, gamma_mn_<m> or gamma_nm_<m> (4 <= m < n); /v1/meta lists those of each n"

Signs = Annotated[
    str,
    Field(
        max_length=1140,
        description="a sign vector: `+`/`-` in the paper's triple order (n <= 20)",
        json_schema_extra={"pattern": SIGNS_PATTERN},
    ),
]
Kind = Annotated[str, Field(max_length=64, description=KIND_TEXT, json_schema_extra={"pattern": KIND_PATTERN})]
# in answers
SignsOut = Annotated[str, Field(description="a sign vector (`+`/`-`)", json_schema_extra={"pattern": SIGNS_PATTERN})]
KindOut = Annotated[str, Field(description=KIND_TEXT, json_schema_extra={"pattern": KIND_PATTERN})]
StatesMap = Annotated[
    dict[str, SignsOut],
    Field(description="state kind -> state label", json_schema_extra={"propertyNames": {"pattern": KIND_PATTERN}}),
]
Normal = Annotated[
    list[Annotated[float, BeforeValidator(finite_number("component of `normal`"))]],
    Field(min_length=3, max_length=3, description="normal of the projection plane (3D input; default [0, 0, 1]: the table seen from above)"),
]
Up = Annotated[
    Literal["z", "y", "x", "-z", "-y", "-x"],
    Field(
        description="the up axis of 3D points (default z; SoftGym / PyFleX: y). Frames are right-handed and "
        "the cloth is seen from above, looking down this axis, so one cloth gives the same signs in any frame. "
        "Exclusive with `normal`."
    ),
]
RowFormat = Annotated[
    Literal["xy", "xyz", "xyzw"],
    Field(
        description="what each row holds; `xyzw` takes rows of 4 numbers (SoftGym / PyFleX particles: x, y, z, "
        "inverse mass) and ignores the 4th. Rows of 4 need it; `xy` / `xyz` only check the row length."
    ),
]
Row = Annotated[
    list[Coord],
    Field(min_length=2, max_length=4, description="[x, y], [x, y, z], or [x, y, z, w] with `row_format` xyzw"),
    BeforeValidator(_row),
]
Tolerance = Annotated[
    float,
    # the constraint before the validator: after it, the schema would say "ge" instead of "minimum"
    Field(ge=0, description="relative to the size of the points (the diagonal of their bounding box, seen from above), "
          "as on the mesh routes: a triple with a point within tolerance x diagonal of the line through the other two "
          "counts as on a wall (default 0: exact signs only)"),
    BeforeValidator(finite_number("`tolerance`", article=False)),
]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class InPlane(Strict):
    """Where the table is, for bodies with 3D points: `up` or `normal` (not both), and `row_format`.

    Bodies that take points inherit it; :func:`check_rows` checks their rows against it.
    """

    up: Up | None = None
    normal: Normal | None = None
    row_format: RowFormat | None = None

    @model_validator(mode="after")
    def _one_frame(self):
        if self.up is not None and self.normal is not None:
            raise ValueError("give 'up' or 'normal', not both")
        return self


ROW_LENGTHS = {"xy": 2, "xyz": 3, "xyzw": 4}


def check_rows(points, row_format: str | None, where: str, allow_null: bool = False) -> None:
    """One clear error for rows of mixed length, rows of 4 without `row_format`, or nulls."""
    dims = set()
    for i, p in enumerate(points):
        if p is None:
            if not allow_null:
                raise ValueError(f"{where}[{i}] is null: occluded points are accepted by /v1/classify only")
            continue
        dims.add(len(p))
    if len(dims) > 1:
        raise ValueError(f"{where}: every point must have the same number of coordinates; got {sorted(dims)}")
    if not dims:
        return
    (dim,) = dims
    if row_format is not None:
        if dim != ROW_LENGTHS[row_format]:
            raise ValueError(f"{where}: row_format {row_format} means rows of {ROW_LENGTHS[row_format]} numbers; got rows of {dim}")
    elif dim == 4:
        raise ValueError(
            f'{where}: rows of 4 numbers: pass "row_format": "xyzw" for x, y, z, w rows (SoftGym / PyFleX '
            "particles: x, y, z, inverse mass; the 4th column is ignored), or send [x, y] or [x, y, z] rows"
        )


def same_dim(points: list[list[float]], where: str) -> None:
    dims = {len(p) for p in points}
    if len(dims) > 1:
        raise ValueError(f"{where}: every point must have the same number of coordinates (2 or 3); got {sorted(dims)}")


def exactly_one_of(**variants: tuple[str, ...]):
    """Class decorator: document a body that takes exactly one of several fields as a ``oneOf``
    of named variants, while the model itself (which checks the rule) stays the one validated.

    ``variants`` maps each variant's schema name to its fields: the first is the one that selects
    it (required there), the others belong to it alone (``kind`` goes with ``state``). Fields named
    in no variant are common to all. Each variant forbids extra fields, so a body matches at
    most one. The selecting fields take no ``null``: give them a non-optional type and default
    None, so that the model refuses what the schema refuses.
    """

    def wrap(cls: type[BaseModel]) -> type[BaseModel]:
        from pydantic import create_model

        owned = {f for fields in variants.values() for f in fields}
        models = []
        for name, fields in variants.items():
            spec = {}
            for fname, info in cls.model_fields.items():
                if fname in owned and fname not in fields:
                    continue
                if fname == fields[0]:
                    tp = Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
                    spec[fname] = (tp, Field(description=info.description))
                else:
                    spec[fname] = (info.annotation, info)
            doc = f"{cls.__name__} given by `{fields[0]}`" + (f" (with {', '.join(fields[1:])})" if fields[1:] else "")
            models.append(create_model(name, __base__=Strict, __doc__=doc, **spec))

        def schema(kls, core_schema, handler):
            if kls is not cls:
                return handler(core_schema)
            gen = handler.generate_json_schema  # the generator itself: each variant becomes a named $ref
            return {"oneOf": [gen.generate_inner(m.__pydantic_core_schema__) for m in models], "description": (cls.__doc__ or "").strip()}

        cls.__get_pydantic_json_schema__ = classmethod(schema)
        cls.__one_of__ = models
        return cls

    return wrap
