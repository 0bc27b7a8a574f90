"""Emitters: turn a :class:`~dsgen.quantized.design.DesignSpec` into files (banner, ROM images, manifest).

Shared helpers live here (:mod:`dsgen.emit.banner`, :mod:`dsgen.emit.rom`,
:mod:`dsgen.emit.manifest`); the VHDL and C emitters build on them. Emitters read every
width, table and address from the spec and compute none; all writes are atomic and the same
spec gives byte-identical files.
"""
