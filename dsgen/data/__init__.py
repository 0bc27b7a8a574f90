"""Trip data: the canonical schema, CSV ingest with validation, and the synthetic generator."""

from dsgen.data.schema import CANONICAL_COLUMNS, SAMPLE_PERIOD_S, Trips

__all__ = ["CANONICAL_COLUMNS", "SAMPLE_PERIOD_S", "Trips"]
