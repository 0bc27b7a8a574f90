"""dsgen: from naturalistic driving data to a verified ANFIS driving-style sensor on a Zynq.

The package is organised as a one-way data flow, each stage a plain value::

    trips (CSV) -> Trips -> segments -> FeatureTable -> clusters -> ANFIS (JAX) -> model.json
    model.json -> DesignSpec -> reference / VHDL / C -> verify (GHDL, gcc)
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
