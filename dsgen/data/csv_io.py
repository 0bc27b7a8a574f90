"""Trip CSV ingest (with validation, other column names and units) and the canonical writer.

Reading names the file, line and column of every problem it finds, and raises
:class:`dsgen.errors.DataError`. Radar gaps (``target_valid`` 0) with empty or NaN range and
range rate are normal data, not errors.

Real data rarely arrives in the canonical form, so :class:`InputFormat` maps other column
names and units onto it, for example feet and ft/s::

    fmt = InputFormat(columns={"speed_mps": "Speed", "range_m": "Range"},
                      units={"speed": "ft/s", "range": "ft", "range_rate": "ft/s"})
    trips = read_trips_csv("my_trips.csv", fmt)
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from dsgen.data.schema import CANONICAL_COLUMNS, Trips
from dsgen.errors import DataError
from dsgen.io_util import atomic_write_bytes

#: Conversion factors to SI, per quantity.
SPEED_UNITS: dict[str, float] = {
    "m/s": 1.0,
    "km/h": 1.0 / 3.6,
    "kph": 1.0 / 3.6,
    "mph": 0.44704,
    "ft/s": 0.3048,
    "fps": 0.3048,
}
LENGTH_UNITS: dict[str, float] = {"m": 1.0, "ft": 0.3048, "km": 1000.0, "yd": 0.9144}
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6}

#: quantity -> (canonical column it scales, table of units)
QUANTITIES: dict[str, tuple[str, dict[str, float]]] = {
    "time": ("time_s", TIME_UNITS),
    "speed": ("speed_mps", SPEED_UNITS),
    "range": ("range_m", LENGTH_UNITS),
    "range_rate": ("range_rate_mps", SPEED_UNITS),
}

_NUMERIC = ("time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid")
_RADAR = ("range_m", "range_rate_mps")


@dataclass(frozen=True)
class InputFormat:
    """How a user's CSV maps onto the canonical trip schema.

    Attributes:
        columns: canonical column name -> the column name in the file (unmapped columns
            keep their canonical name). ``target_valid`` may map to ``""`` when the file has
            no such column: a target then counts as valid wherever the range is present.
        units: quantity (``time``, ``speed``, ``range``, ``range_rate``) -> unit name, see
            :data:`QUANTITIES`; unnamed quantities are SI.
        range_rate_sign: ``+1`` when the file's range rate is lead minus host speed (the
            canonical convention, positive while the gap opens), ``-1`` when it is host minus lead.
        delimiter: the field separator.
    """

    columns: Mapping[str, str] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    range_rate_sign: int = 1
    delimiter: str = ","

    def __post_init__(self) -> None:
        for canon in self.columns:
            if canon not in CANONICAL_COLUMNS:
                raise DataError(
                    f"unknown canonical column '{canon}' in the column mapping "
                    f"(expected one of {', '.join(CANONICAL_COLUMNS)})"
                )
        for qty, unit in self.units.items():
            if qty not in QUANTITIES:
                raise DataError(f"unknown quantity '{qty}' in the units (expected one of {', '.join(QUANTITIES)})")
            table = QUANTITIES[qty][1]
            if unit not in table:
                raise DataError(f"unknown unit '{unit}' for {qty} (expected one of {', '.join(table)})")
        if self.range_rate_sign not in (1, -1):
            raise DataError("range_rate_sign must be +1 or -1")
        if len(self.delimiter) != 1:
            raise DataError("the delimiter must be one character")

    def source_name(self, canonical: str) -> str:
        return self.columns.get(canonical, canonical)

    def scale(self, canonical: str) -> float:
        for qty, (col, table) in QUANTITIES.items():
            if col == canonical:
                return table[self.units.get(qty, next(iter(table)))]
        return 1.0

    @classmethod
    def from_options(cls, column_specs: Iterable[str] = (), unit_specs: Iterable[str] = (),
                     range_rate_sign: int = 1, delimiter: str = ",") -> "InputFormat":
        """Build from CLI-style ``canonical=source`` and ``quantity=unit`` strings."""
        columns: dict[str, str] = {}
        for spec in column_specs:
            canon, sep, src = spec.partition("=")
            if not sep:
                raise DataError(f"column mapping '{spec}' is not of the form canonical=source, e.g. speed_mps=Speed")
            columns[canon.strip()] = src.strip()
        units: dict[str, str] = {}
        for spec in unit_specs:
            for part in spec.split(","):
                qty, sep, unit = part.partition("=")
                if not sep:
                    raise DataError(f"unit '{part}' is not of the form quantity=unit, e.g. speed=mph")
                units[qty.strip()] = unit.strip()
        return cls(columns=columns, units=units, range_rate_sign=range_rate_sign, delimiter=delimiter)


def _parse_floats(values: list[str], column: str, source: str, first_line: int,
                  allow_nan: np.ndarray | None) -> np.ndarray:
    """Vectorized float parse; on failure, find and report the first bad value."""
    cleaned = ["nan" if v.strip() == "" else v for v in values]
    try:
        arr = np.array(cleaned, dtype=np.float64)
    except ValueError:
        for i, v in enumerate(cleaned):
            try:
                float(v)
            except ValueError:
                raise DataError(f"'{values[i]}' is not a number", source=source, line=first_line + i,
                                column=column) from None
        raise  # pragma: no cover - numpy and float() disagree
    bad = ~np.isfinite(arr)
    if allow_nan is not None:
        bad &= ~(allow_nan & np.isnan(arr))
    if bad.any():
        i = int(np.argmax(bad))
        what = "is empty" if values[i].strip() == "" else f"is '{values[i]}'"
        extra = " (missing range and range rate are only allowed where target_valid is 0)" if allow_nan is not None else ""
        raise DataError(f"value {what}, expected a finite number{extra}", source=source,
                        line=first_line + i, column=column)
    return arr


def read_text_file(path: str | os.PathLike[str]) -> str:
    """The UTF-8 text of a data file (a BOM is dropped), or a :class:`DataError` naming it."""
    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise DataError("no such file", source=src)
    try:
        return p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(f"not a UTF-8 text file ({exc.reason} at byte {exc.start})", source=src) from None


def read_trips_csv(path: str | os.PathLike[str], fmt: InputFormat | None = None) -> Trips:
    """Read and validate a trip CSV (canonical, or mapped through *fmt*).

    Rows of one trip need not be contiguous in the file; they are grouped per trip in order of
    first appearance, and within a trip the time must strictly increase in file order.

    Raises:
        DataError: naming file, line and column for a missing file or column, an empty file,
            a non-numeric, NaN or negative value, a non-increasing or duplicate time stamp, a
            trip with mixed drivers, or a ``target_valid`` other than 0/1.
    """
    fmt = fmt or InputFormat()
    return parse_trips_csv(read_text_file(path), fmt, source=str(path))


def parse_trips_csv(text: str, fmt: InputFormat | None = None, *, source: str = "<string>") -> Trips:
    """Parse CSV *text*; see :func:`read_trips_csv`."""
    fmt = fmt or InputFormat()
    reader = csv.reader(io.StringIO(text), delimiter=fmt.delimiter)
    try:
        header = next(reader)
    except StopIteration:
        raise DataError("the file is empty (expected a header line and at least one data row)",
                        source=source) from None
    except csv.Error as exc:
        raise DataError(f"malformed CSV: {exc}", source=source, line=1) from None
    header = [h.strip() for h in header]
    index: dict[str, int] = {}
    for canon in CANONICAL_COLUMNS:
        name = fmt.source_name(canon)
        if canon == "target_valid" and name == "":
            continue
        if name not in header:
            hint = f" (mapped from '{canon}')" if name != canon else ""
            raise DataError(
                f"missing column '{name}'{hint}; the header has: {', '.join(header) or '(nothing)'}",
                source=source, line=1)
        index[canon] = header.index(name)
    width = len(header)
    rows: list[list[str]] = []
    try:
        for row in reader:
            if not row or (len(row) == 1 and row[0].strip() == ""):
                raise DataError("empty line inside the data", source=source, line=reader.line_num)
            if len(row) != width:
                raise DataError(f"has {len(row)} fields, the header has {width}", source=source,
                                line=reader.line_num)
            rows.append(row)
    except csv.Error as exc:
        raise DataError(f"malformed CSV: {exc}", source=source, line=reader.line_num) from None
    if not rows:
        raise DataError("the file has a header but no data rows", source=source)
    cols = list(zip(*rows))
    first = 2
    trip_raw = [v.strip() for v in cols[index["trip_id"]]]
    driver_raw = [v.strip() for v in cols[index["driver_id"]]]
    for name, vals in (("trip_id", trip_raw), ("driver_id", driver_raw)):
        if "" in vals:
            raise DataError("empty identifier", source=source, line=first + vals.index(""),
                            column=fmt.source_name(name))

    def col(canon: str) -> list[str]:
        return list(cols[index[canon]])

    if "target_valid" in index:
        tv_vals = col("target_valid")
        tv = _parse_floats(tv_vals, fmt.source_name("target_valid"), source, first, None)
        bad = (tv != 0) & (tv != 1)
        if bad.any():
            i = int(np.argmax(bad))
            raise DataError(f"is '{tv_vals[i]}', expected 0 or 1", source=source, line=first + i,
                            column=fmt.source_name("target_valid"))
        valid = tv == 1
    else:
        valid = np.array([v.strip() not in ("", "nan", "NaN") for v in col("range_m")])
    arrays: dict[str, np.ndarray] = {}
    for canon in ("time_s", "speed_mps", "range_m", "range_rate_mps"):
        allow = ~valid if canon in _RADAR else None
        arr = _parse_floats(col(canon), fmt.source_name(canon), source, first, allow)
        arrays[canon] = arr * fmt.scale(canon)
    arrays["range_rate_mps"] = arrays["range_rate_mps"] * fmt.range_rate_sign
    for canon in ("speed_mps", "range_m"):
        neg = arrays[canon] < 0
        if neg.any():
            i = int(np.argmax(neg))
            raise DataError(f"negative value {col(canon)[i].strip()}, expected >= 0", source=source,
                            line=first + i, column=fmt.source_name(canon))
    # Invalid radar samples carry no range information, whatever the file says.
    for canon in _RADAR:
        arrays[canon] = np.where(valid, arrays[canon], np.nan)

    # Group rows per trip (stable, first-appearance order) and check each trip.
    names, first_pos, codes = np.unique(np.array(trip_raw, dtype=object), return_index=True, return_inverse=True)
    order_of_trip = np.argsort(first_pos, kind="stable")
    rank = np.empty_like(order_of_trip)
    rank[order_of_trip] = np.arange(len(order_of_trip))
    trip_code = rank[codes]
    perm = np.argsort(trip_code, kind="stable")
    counts = np.bincount(trip_code, minlength=len(names))
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    trip_names = tuple(str(names[k]) for k in order_of_trip)

    drivers = np.array(driver_raw, dtype=object)[perm]
    same_trip = trip_code[perm][1:] == trip_code[perm][:-1]
    mixed = same_trip & (drivers[1:] != drivers[:-1])
    if mixed.any():
        j = int(np.argmax(mixed)) + 1
        trip = trip_names[trip_code[perm][j]]
        raise DataError(
            f"trip '{trip}' has mixed drivers ('{drivers[j - 1]}' and '{drivers[j]}'); a trip belongs to one driver",
            source=source, line=first + int(perm[j]), column=fmt.source_name("driver_id"))
    t = arrays["time_s"][perm]
    dt = np.diff(t)
    not_inc = same_trip & (dt <= 0)
    if not_inc.any():
        j = int(np.argmax(not_inc)) + 1
        trip = trip_names[trip_code[perm][j]]
        what = "duplicate time stamp" if dt[j - 1] == 0 else "time goes backwards"
        raise DataError(
            f"{what} in trip '{trip}': {t[j]:g} s after {t[j - 1]:g} s (time must strictly increase within a trip)",
            source=source, line=first + int(perm[j]), column=fmt.source_name("time_s"))
    driver_of_trip = tuple(str(drivers[starts[k]]) for k in range(len(trip_names)))
    return Trips(
        trip_names=trip_names,
        driver_of_trip=driver_of_trip,
        trip_starts=starts,
        time_s=t,
        speed_mps=arrays["speed_mps"][perm],
        range_m=arrays["range_m"][perm],
        range_rate_mps=arrays["range_rate_mps"][perm],
        target_valid=valid[perm],
        source=source,
    )


#: Decimals of each float column in the canonical CSV.
CSV_DECIMALS: dict[str, int] = {"time_s": 2, "speed_mps": 3, "range_m": 3, "range_rate_mps": 3}


def _fmt_column(values: np.ndarray, decimals: int) -> np.ndarray:
    """Fixed-decimal strings (as ``%.{decimals}f`` of the snapped value), empty for NaN.

    Vectorized through integers: ``round(v * 10**d)`` split into integer and fraction digits,
    so ``-0.000`` never appears.
    """
    nan = np.isnan(values)
    k = np.rint(np.where(nan, 0.0, values) * 10.0**decimals).astype(np.int64)
    a = np.abs(k)
    text = np.strings.add(np.strings.add((a // 10**decimals).astype(str), "."),
                          np.strings.zfill((a % 10**decimals).astype(str), decimals))
    text = np.where(k < 0, np.strings.add("-", text), text)
    return np.where(nan, "", text)


def snap_to_csv_grid(trips: Trips) -> Trips:
    """*trips* with every value exactly as the canonical CSV stores and reads it back.

    ``round(v * 10**d) / 10**d`` is the double nearest to a ``d``-decimal number, which is what
    parsing its ``%.{d}f`` text gives, so ``parse(trips_to_csv_bytes(t))`` and
    ``snap_to_csv_grid(t)`` hold identical arrays (tested), without the text round trip.
    """
    def snap(v: np.ndarray, d: int) -> np.ndarray:
        return np.round(v * 10.0**d) / 10.0**d + 0.0

    snapped = {c: snap(getattr(trips, c), d) for c, d in CSV_DECIMALS.items()}
    for c in _RADAR:
        snapped[c] = np.where(trips.target_valid, snapped[c], np.nan)
    return replace(trips, **snapped)


def _quote_id(value: str) -> str:
    """An identifier as one CSV field (quoted only when it holds a comma, quote or line break)."""
    if any(ch in value for ch in ',"\r\n'):
        return '"' + value.replace('"', '""') + '"'
    return value


def trips_to_csv_bytes(trips: Trips) -> bytes:
    """The canonical CSV of *trips* (LF line ends, fixed decimals): equal Trips give equal bytes."""
    idx = trips.trip_index
    cols = [
        np.array([_quote_id(v) for v in trips.trip_names] or [""])[idx],
        np.array([_quote_id(v) for v in trips.driver_of_trip] or [""])[idx],
        *(_fmt_column(getattr(trips, c), d) for c, d in CSV_DECIMALS.items()),
        np.where(trips.target_valid, "1", "0"),
    ]
    rows = cols[0]
    for col in cols[1:]:
        rows = np.strings.add(np.strings.add(rows, ","), col)
    return "".join(line + "\n" for line in [",".join(CANONICAL_COLUMNS), *rows.tolist()]).encode("utf-8")


def write_trips_csv(trips: Trips, path: str | os.PathLike[str]) -> None:
    """Write *trips* as a canonical trip CSV, atomically."""
    atomic_write_bytes(path, trips_to_csv_bytes(trips))

