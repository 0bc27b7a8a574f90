"""Machine-readable register descriptions of the accelerator: ``regmap.json`` and CMSIS-SVD.

The register map (:class:`~dsgen.quantized.regmap.RegisterMap`) is described once; the VHDL AXI
decoder, the C ``_hw.h`` and these descriptions are all generated from it. In the manner of
LiteX's ``csr.json`` and ``.svd`` exports, both emitted folders carry

* ``regmap.json`` (:data:`REGMAP_JSON`): :meth:`RegisterMap.to_json
  <dsgen.quantized.regmap.RegisterMap.to_json>`, canonical JSON with the dsgen version and the
  spec hash (and, in the C folder, the board's base address);
* ``<design>.svd`` (:func:`svd_name`): a CMSIS-SVD 1.3 device with one peripheral, what
  embedded debuggers and register viewers load for the PS software (the peripheral at the
  base address of the C board options; in the VHDL folder, which knows no bus address, at
  :data:`~dsgen.quantized.regmap.DEFAULT_BASE_ADDRESS`, Vivado's first M_AXI_GP0 slave).

:func:`parse_svd` (:func:`svd_to_regmap`) reads an SVD back into an equal register map,
which is how the round trip is tested. Both texts are byte-stable: the same spec, design
name and base address give the same bytes.

How the map is encoded in SVD:

* register ``access``: ``RO``/``RW``/``WO`` -> ``read-only``/``read-write``/``write-only``; every
  field has its register's access; ``resetValue`` is the value after reset (for a constant
  register the value it always reads), ``resetMask`` 0xFFFFFFFF (bits outside the fields read 0);
* a ``signed`` register (OUTPUT_k) has ``<dataType>int32_t</dataType>``, the others ``uint32_t``;
* a self-clearing field (CONTROL.start, CONTROL.soft_reset) is ``write-only`` with
  ``<modifiedWriteValues>oneToSet</modifiedWriteValues>``. SVD has no "self-clearing" token;
  ``oneToSet`` is the standard value that says exactly what a write does here (a 1 triggers,
  a 0 has no effect, so software never needs a read-modify-write), and ``write-only`` says a
  read does not return the bit (the decoder returns 0). The other tokens would be wrong:
  ``oneToToggle``/``set``/``modify`` describe stored state, ``writeConstraint`` only limits
  values. No ``readAction`` is emitted because no dsgen register has a read side effect
  (reading STATUS does not clear ``done``; ``start`` and ``soft_reset`` do);
* which registers are constant (ID, VERSION, CONFIG, SPEC_HASH, LATENCY: fixed at generation
  time) and the full spec hash have no SVD element: they go into the device's
  ``<vendorExtensions>`` (``<dsgen><specHash>``, ``<constantRegisters>``), which the schema
  lets every tool skip.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from dsgen.emit.banner import banner_lines
from dsgen.errors import SpecError
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.regmap import DATA_WIDTH, DEFAULT_BASE_ADDRESS, Field, Register, RegisterMap, check_base_address

#: The JSON description's file name in both emitted folders.
REGMAP_JSON: str = "regmap.json"
#: The CMSIS-SVD schema version written (``schemaVersion``).
SVD_SCHEMA_VERSION: str = "1.3"
#: ``<access>`` of each register-map access mode, and back.
SVD_ACCESS: dict[str, str] = {"RO": "read-only", "RW": "read-write", "WO": "write-only"}
_ACCESS_OF_SVD: dict[str, str] = {v: k for k, v in SVD_ACCESS.items()}
#: ``<modifiedWriteValues>`` of a self-clearing (write-1 pulse) field (see the module doc).
SELF_CLEARING_WRITE: str = "oneToSet"
_XSI = "http://www.w3.org/2001/XMLSchema-instance"
_IDENTIFIER = re.compile(r"[_A-Za-z][_A-Za-z0-9]*$")


def svd_name(design: str) -> str:
    """File name of the SVD of *design* (``<design>.svd``)."""
    return f"{design}.svd"


def regmap_json(spec: DesignSpec, design: str, *, base_address: int | None = None, banner: tuple[str, ...] = ()) -> str:
    """``regmap.json`` of *spec* for *design* (``base_address`` None: no bus address recorded)."""
    return spec.regmap.to_json(
        name=design,
        dsgen_version=spec.dsgen_version,
        spec_hash=spec.spec_hash,
        base_address=base_address,
        banner=banner,
    )


def _comment(lines: list[str]) -> str:
    # "--" may not occur inside an XML comment
    return "<!--\n" + "".join(f"  {ln.replace('--', '- -')}\n" for ln in lines) + "-->\n"


def _sub(parent: ET.Element, tag: str, text: str | int | None = None) -> ET.Element:
    el = ET.SubElement(parent, tag)
    if text is not None:
        el.text = str(text)
    return el


def render_svd(
    regmap: RegisterMap,
    *,
    name: str,
    version: str,
    description: str,
    base_address: int = DEFAULT_BASE_ADDRESS,
    spec_hash: str = "",
    banner: tuple[str, ...] = (),
) -> str:
    """The CMSIS-SVD 1.3 text of *regmap*: a device *name* with one peripheral ``NAME`` at *base_address*.

    *banner* lines open the file as an XML comment. Element order follows the CMSIS-SVD 1.3
    schema; ``ElementTree`` keeps it and the attribute order, so the text is byte-stable.
    """
    if not _IDENTIFIER.match(name):
        raise SpecError(f"SVD: device name {name!r} is not a C identifier")
    check_base_address(base_address)
    dev = ET.Element(
        "device",
        {"schemaVersion": SVD_SCHEMA_VERSION, "xmlns:xs": _XSI, "xs:noNamespaceSchemaLocation": "CMSIS-SVD.xsd"},
    )
    _sub(dev, "name", name)
    _sub(dev, "version", version or "0")
    _sub(dev, "description", description)
    _sub(dev, "addressUnitBits", 8)
    _sub(dev, "width", DATA_WIDTH)
    _sub(dev, "size", DATA_WIDTH)
    _sub(dev, "access", SVD_ACCESS["RW"])
    _sub(dev, "resetValue", "0x00000000")
    _sub(dev, "resetMask", "0xFFFFFFFF")
    per = _sub(_sub(dev, "peripherals"), "peripheral")
    _sub(per, "name", name.upper())
    _sub(per, "version", version or "0")
    _sub(per, "description", description)
    _sub(per, "baseAddress", f"0x{base_address:08X}")
    block = _sub(per, "addressBlock")
    _sub(block, "offset", "0x0")
    _sub(block, "size", f"0x{regmap.span_bytes:X}")
    _sub(block, "usage", "registers")
    regs = _sub(per, "registers")
    for r in regmap:
        access = SVD_ACCESS[r.access]
        reg = _sub(regs, "register")
        _sub(reg, "name", r.name)
        if r.description:
            _sub(reg, "description", r.description)
        _sub(reg, "addressOffset", f"0x{r.offset:02X}")
        _sub(reg, "size", DATA_WIDTH)
        _sub(reg, "access", access)
        _sub(reg, "resetValue", f"0x{r.reset:08X}")
        _sub(reg, "resetMask", "0xFFFFFFFF")
        _sub(reg, "dataType", "int32_t" if r.signed else "uint32_t")
        if r.fields:
            fields = _sub(reg, "fields")
            for f in r.fields:
                fe = _sub(fields, "field")
                _sub(fe, "name", f.name)
                if f.description:
                    _sub(fe, "description", f.description)
                _sub(fe, "bitOffset", f.lsb)
                _sub(fe, "bitWidth", f.width)
                _sub(fe, "access", access)
                if f.self_clearing:
                    _sub(fe, "modifiedWriteValues", SELF_CLEARING_WRITE)
    ext = _sub(_sub(dev, "vendorExtensions"), "dsgen")
    if spec_hash:
        _sub(ext, "specHash", spec_hash)
    _sub(ext, "constantRegisters", " ".join(r.name for r in regmap if r.constant))
    ET.indent(dev, space="  ")
    head = '<?xml version="1.0" encoding="utf-8"?>\n' + (_comment(list(banner)) if banner else "")
    return head + ET.tostring(dev, encoding="unicode") + "\n"


def design_svd(
    spec: DesignSpec, design: str, *, base_address: int = DEFAULT_BASE_ADDRESS, banner: tuple[str, ...] = ()
) -> str:
    """The SVD of *spec*'s accelerator named *design* at *base_address* (:func:`render_svd`)."""
    desc = (
        f"dsgen ANFIS driving-style accelerator, AXI4-Lite slave ({spec.arch} architecture, "
        f"{spec.n_inputs} inputs, {spec.n_cores} cores, latency {spec.latency_cycles} cycles; "
        f"spec {spec.spec_hash[:16]})"
    )
    return render_svd(
        spec.regmap,
        name=design,
        version=spec.dsgen_version,
        description=desc,
        base_address=base_address,
        spec_hash=spec.spec_hash,
        banner=banner,
    )


def register_descriptions(spec: DesignSpec, design: str, *, base_address: int | None = None) -> dict[str, str]:
    """``{REGMAP_JSON: ..., "<design>.svd": ...}`` of an emitted folder.

    *base_address* None (the VHDL folder): the JSON records none and the SVD places the
    peripheral at :data:`~dsgen.quantized.regmap.DEFAULT_BASE_ADDRESS`.
    """
    lines = tuple(banner_lines(spec))
    svd_lines = lines + (
        "CMSIS-SVD 1.3 description of the accelerator's registers (the map of the VHDL "
        "decoder and the C _hw.h); regmap.json holds the same map.",
    )
    return {
        REGMAP_JSON: regmap_json(spec, design, base_address=base_address, banner=lines),
        svd_name(design): design_svd(
            spec, design, banner=svd_lines, base_address=DEFAULT_BASE_ADDRESS if base_address is None else base_address
        ),
    }


# ---- reading an SVD back -------------------------------------------------------------------------
@dataclass(frozen=True)
class SvdDevice:
    """What :func:`parse_svd` read: the device, its one peripheral and the register map."""

    name: str
    version: str
    description: str
    peripheral: str
    base_address: int
    block_size: int
    regmap: RegisterMap
    spec_hash: str = ""


_SCALED = re.compile(r"\+?(0[xX][0-9a-fA-F]+|#[01]+|[0-9]+)([kmgtKMGT]?)$")


def svd_int(text: str | None, what: str = "value") -> int:
    """A ``scaledNonNegativeInteger`` (``0x1F``, ``#101`` binary, ``31``, ``4k``)."""
    m = _SCALED.match((text or "").strip())
    if not m:
        raise SpecError(f"SVD: {what} {text!r} is not a non-negative integer")
    digits, scale = m.groups()
    value = (
        int(digits[2:], 16) if digits[:2] in ("0x", "0X") else int(digits[1:], 2) if digits[0] == "#" else int(digits)
    )
    return value << (10 * "kmgt".index(scale.lower()) + 10) if scale else value


def _text(el: ET.Element, tag: str, what: str, default: str | None = None) -> str:
    child = el.find(tag)
    if child is None or child.text is None:
        if default is None:
            raise SpecError(f"SVD: {what} has no <{tag}>")
        return default
    return child.text.strip()


def _props(el: ET.Element, inherited: dict[str, str]) -> dict[str, str]:
    """The registerPropertiesGroup of *el* over the *inherited* one (device > peripheral > register)."""
    out = dict(inherited)
    for tag in ("size", "access", "resetValue", "resetMask"):
        child = el.find(tag)
        if child is not None and child.text:
            out[tag] = child.text.strip()
    return out


def _bit_range(fe: ET.Element, what: str) -> tuple[int, int]:
    """(lsb, width) of a field in any of the three SVD styles."""
    if fe.find("bitOffset") is not None:
        return svd_int(_text(fe, "bitOffset", what), what), svd_int(_text(fe, "bitWidth", what, "1"), what)
    if fe.find("lsb") is not None:
        lsb, msb = svd_int(_text(fe, "lsb", what), what), svd_int(_text(fe, "msb", what), what)
        return lsb, msb - lsb + 1
    m = re.match(r"\[(\d+):(\d+)\]$", _text(fe, "bitRange", what))
    if not m:
        raise SpecError(f"SVD: {what}: bitRange {fe.findtext('bitRange')!r} is not [msb:lsb]")
    return int(m.group(2)), int(m.group(1)) - int(m.group(2)) + 1


def parse_svd(text: str) -> SvdDevice:
    """Read a CMSIS-SVD text of one peripheral (as :func:`render_svd` writes) into a register map.

    Register properties are inherited (device, peripheral, register, field) as the standard
    defines. Raises :class:`SpecError` for what a dsgen map cannot hold: another register
    size, dim arrays or clusters, a field access other than its register's, read side
    effects, a ``modifiedWriteValues`` other than the self-clearing ``oneToSet``.
    """
    try:
        dev = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SpecError(f"SVD: not well-formed XML ({exc})") from None
    if dev.tag != "device":
        raise SpecError(f"SVD: root element <{dev.tag}>, expected <device>")
    if (
        svd_int(_text(dev, "addressUnitBits", "device"), "addressUnitBits") != 8
        or svd_int(_text(dev, "width", "device"), "width") != DATA_WIDTH
    ):
        raise SpecError("SVD: expected addressUnitBits 8 and width 32")
    periphs = dev.findall("peripherals/peripheral")
    if len(periphs) != 1:
        raise SpecError(f"SVD: {len(periphs)} peripherals, expected one")
    (per,) = periphs
    pname = _text(per, "name", "peripheral")
    dev_props = _props(dev, {"size": str(DATA_WIDTH), "resetValue": "0", "resetMask": "0xFFFFFFFF"})
    per_props = _props(per, dev_props)
    blocks = per.findall("addressBlock")
    if len(blocks) != 1 or svd_int(_text(blocks[0], "offset", "addressBlock"), "offset") != 0:
        raise SpecError(f"SVD: peripheral {pname}: expected one addressBlock at offset 0")
    block_size = svd_int(_text(blocks[0], "size", "addressBlock"), "addressBlock size")
    regs_el = per.find("registers")
    if regs_el is None:
        raise SpecError(f"SVD: peripheral {pname} has no <registers>")
    ext = dev.find("vendorExtensions/dsgen")
    constants = set((ext.findtext("constantRegisters") or "").split()) if ext is not None else set()
    registers: list[Register] = []
    for el in regs_el:
        if el.tag != "register" or el.find("dim") is not None:
            raise SpecError(
                f"SVD: peripheral {pname}: <{el.tag}> {'with dim ' if el.tag == 'register' else ''}is not supported"
            )
        name = _text(el, "name", "register")
        what = f"register {name}"
        props = _props(el, per_props)
        if svd_int(props["size"], f"{what} size") != DATA_WIDTH:
            raise SpecError(f"SVD: {what}: size {props['size']}, expected {DATA_WIDTH}")
        if props.get("access") not in _ACCESS_OF_SVD:
            raise SpecError(f"SVD: {what}: access {props.get('access')!r} not in {sorted(_ACCESS_OF_SVD)}")
        access = _ACCESS_OF_SVD[props["access"]]
        for tag in ("readAction", "modifiedWriteValues", "writeConstraint", "alternateRegister"):
            if el.find(tag) is not None:
                raise SpecError(f"SVD: {what}: register-level <{tag}> is not supported (put it on the fields)")
        dtype = el.findtext("dataType", "uint32_t").strip()
        if dtype not in ("uint32_t", "int32_t"):
            raise SpecError(f"SVD: {what}: dataType {dtype!r}, expected uint32_t or int32_t")
        fields: list[Field] = []
        for fe in el.findall("fields/field"):
            fname = _text(fe, "name", f"a field of {what}")
            fwhat = f"{what} field {fname}"
            lsb, width = _bit_range(fe, fwhat)
            faccess = fe.findtext("access", props["access"]).strip()
            if faccess != props["access"]:
                raise SpecError(f"SVD: {fwhat}: access {faccess!r} differs from its register's {props['access']!r}")
            if fe.find("readAction") is not None or fe.find("writeConstraint") is not None:
                raise SpecError(f"SVD: {fwhat}: readAction and writeConstraint are not supported")
            mwv = fe.findtext("modifiedWriteValues")
            if mwv is not None and mwv.strip() != SELF_CLEARING_WRITE:
                raise SpecError(
                    f"SVD: {fwhat}: modifiedWriteValues {mwv.strip()!r}; only "
                    f"{SELF_CLEARING_WRITE!r} (a self-clearing write-1 bit) is supported"
                )
            fields.append(Field(fname, lsb, width, fe.findtext("description", "").strip(), mwv is not None))
        reset = svd_int(props["resetValue"], f"{what} resetValue") & svd_int(props["resetMask"], f"{what} resetMask")
        offset = svd_int(_text(el, "addressOffset", what), f"{what} addressOffset")
        if offset + 4 > block_size:
            raise SpecError(f"SVD: {what} at 0x{offset:X} lies outside the address block (0x{block_size:X} bytes)")
        registers.append(
            Register(
                name,
                offset,
                access,
                reset,
                tuple(fields),
                el.findtext("description", "").strip(),
                name in constants,
                dtype == "int32_t",
            )
        )
    unknown = constants - {r.name for r in registers}
    if unknown:
        raise SpecError(f"SVD: constantRegisters names no register: {sorted(unknown)}")
    if not registers:
        raise SpecError(f"SVD: peripheral {pname} has no registers")
    rm = RegisterMap(tuple(registers))
    return SvdDevice(
        name=_text(dev, "name", "device"),
        version=_text(dev, "version", "device"),
        description=_text(dev, "description", "device"),
        peripheral=pname,
        base_address=svd_int(_text(per, "baseAddress", "peripheral"), "baseAddress"),
        block_size=block_size,
        regmap=rm,
        spec_hash=(ext.findtext("specHash") or "").strip() if ext is not None else "",
    )


def svd_to_regmap(text: str) -> RegisterMap:
    """The register map of an SVD text (:func:`parse_svd`)."""
    return parse_svd(text).regmap
