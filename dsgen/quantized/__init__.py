"""The quantized design spec: the one source of truth for every width, table and address."""
