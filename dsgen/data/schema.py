"""The canonical trip table.

One row per sample at 10 Hz (:data:`SAMPLE_PERIOD_S`)::

    trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid

``range_rate_mps`` is lead speed minus host speed (negative while closing in);
``target_valid`` is 1 while the radar tracks a lead vehicle in the host's lane. While no
target is tracked, ``range_m`` and ``range_rate_mps`` may be empty or NaN.

In memory a :class:`Trips` holds every column as one numpy array, samples of one trip
contiguous and in time order, with ``trip_starts`` as CSR-style offsets: trip ``k`` is
``slice(trip_starts[k], trip_starts[k + 1])``. This lets every feature computation run
vectorized over all trips at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dsgen.errors import printable  # noqa: F401 - re-exported for the data modules

CANONICAL_COLUMNS: tuple[str, ...] = (
    "trip_id",
    "driver_id",
    "time_s",
    "speed_mps",
    "range_m",
    "range_rate_mps",
    "target_valid",
)

#: Nominal sampling period of the trip data (SHRP2 and the synthetic generator: 10 Hz).
SAMPLE_PERIOD_S: float = 0.1

#: A time step longer than this many sample periods is a gap (samples missing), not one step.
GAP_PERIODS: float = 1.5

#: Largest plausible magnitude of each numeric column, in SI units: ``|time_s|``, ``speed_mps``,
#: ``range_m`` and ``|range_rate_mps|``. Speed and range are also ``>= 0``. The defaults leave
#: room for any road vehicle (100 m/s = 360 km/h), any automotive radar (1 km) and Unix time
#: stamps in seconds (1e10 s is year 2286), and catch unit mistakes such as km/h read as m/s.
#: Override them with :attr:`dsgen.data.csv_io.InputFormat.limits` (``--limit``).
PLAUSIBLE_MAX: dict[str, float] = {
    "time_s": 1e10,
    "speed_mps": 100.0,
    "range_m": 1000.0,
    "range_rate_mps": 100.0,
}


@dataclass(frozen=True, eq=False)
class Trips:
    """All samples of all trips, column-wise.

    Attributes:
        trip_names: trip identifiers, one per trip, in file order.
        driver_of_trip: driver identifier of each trip (one driver per trip).
        trip_starts: int64 offsets, length ``n_trips + 1``; trip ``k`` covers samples
            ``trip_starts[k]:trip_starts[k + 1]``.
        time_s, speed_mps, range_m, range_rate_mps: float64 per sample; range and range
            rate are NaN where no target is tracked.
        target_valid: bool per sample.
        source: where the data came from (a file name or ``"synthetic(seed=...)"``).
    """

    trip_names: tuple[str, ...]
    driver_of_trip: tuple[str, ...]
    trip_starts: np.ndarray
    time_s: np.ndarray
    speed_mps: np.ndarray
    range_m: np.ndarray
    range_rate_mps: np.ndarray
    target_valid: np.ndarray
    source: str = field(default="<memory>")

    def __post_init__(self) -> None:
        n = int(self.trip_starts[-1]) if len(self.trip_starts) else 0
        if len(self.trip_starts) != len(self.trip_names) + 1 or self.trip_starts[0] != 0:
            raise ValueError("trip_starts must have n_trips + 1 offsets starting at 0")
        if len(self.driver_of_trip) != len(self.trip_names):
            raise ValueError("driver_of_trip must have one entry per trip")
        for name in ("time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"column {name} has {len(getattr(self, name))} samples, expected {n}")

    @property
    def n_trips(self) -> int:
        return len(self.trip_names)

    @property
    def n_samples(self) -> int:
        return int(self.trip_starts[-1])

    @property
    def trip_index(self) -> np.ndarray:
        """Trip number (0-based) of every sample."""
        return np.repeat(np.arange(self.n_trips), np.diff(self.trip_starts))

    def trip_slice(self, k: int) -> slice:
        return slice(int(self.trip_starts[k]), int(self.trip_starts[k + 1]))

    @property
    def drivers(self) -> tuple[str, ...]:
        """Distinct drivers in order of first appearance."""
        return tuple(dict.fromkeys(self.driver_of_trip))
