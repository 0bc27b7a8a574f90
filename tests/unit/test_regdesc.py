"""Register descriptions (regmap.json, CMSIS-SVD): byte-stable, round trip to an equal register
map, the SVD 1.3 layout, and agreement with what the VHDL AXI decoder and the C ``_hw.h``
implement (statically; ``tests/sim/test_regdesc_sim.py`` drives the decoder in GHDL)."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from dsgen.emit import manifest as manifest_mod
from dsgen.emit import regdesc
from dsgen.emit.c import render_c
from dsgen.emit.c_decls import BoardOptions, CAppOptions
from dsgen.emit.vhdl import build_design, emit_vhdl, render_design
from dsgen.errors import SpecError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions
from dsgen.quantized.regmap import DEFAULT_BASE_ADDRESS, RegisterMap, regmap_json_meta
from dsgen.verify.integrity import compare_with_render

CONFIGS = [  # n_inputs, n_mfs, n_cores, options
    (3, 3, 3, {}),
    (1, 2, 2, {}),
    (4, 2, 5, {"input_bits": 5}),
    (2, 3, 1, {"arch": "stream"}),
]


def _spec(n: int, m: int, k: int, options: dict):
    cores = trained_like_cores(n_inputs=n, n_mfs=m, n_cores=k, seed=n + 10 * k)
    return build_spec(cores, np.zeros(n), np.ones(n), SpecOptions(**options))


@pytest.fixture(scope="module", params=CONFIGS, ids=lambda c: f"n{c[0]}m{c[1]}k{c[2]}{c[3].get('arch', '')}")
def spec(request):
    return _spec(*request.param)


@pytest.fixture(scope="module")
def default_spec():
    return _spec(*CONFIGS[0])


# ---- an independent reading of the SVD (ElementTree only, nothing of dsgen.emit.regdesc) ---------
def read_svd(text: str) -> dict:
    """{"base", "block", "regs": {name: {offset, access, reset, signed, fields: {name: (lsb, width, access, mwv)}}}}."""
    dev = ET.fromstring(text)
    (per,) = dev.findall("peripherals/peripheral")
    regs = {}
    for r in per.findall("registers/register"):
        regs[r.findtext("name")] = {
            "offset": int(r.findtext("addressOffset"), 0),
            "access": r.findtext("access"),
            "reset": int(r.findtext("resetValue"), 0),
            "size": int(r.findtext("size")),
            "signed": r.findtext("dataType") == "int32_t",
            "fields": {
                f.findtext("name"): (
                    int(f.findtext("bitOffset")),
                    int(f.findtext("bitWidth")),
                    f.findtext("access"),
                    f.findtext("modifiedWriteValues"),
                )
                for f in r.findall("fields/field")
            },
        }
    return {
        "base": int(per.findtext("baseAddress"), 0),
        "block": int(per.findtext("addressBlock/size"), 0),
        "regs": regs,
        "constants": dev.findtext("vendorExtensions/dsgen/constantRegisters").split(),
    }


SVD_ACCESS = {"RO": "read-only", "RW": "read-write", "WO": "write-only"}


def assert_svd_matches(svd: dict, rm: RegisterMap) -> None:
    assert list(svd["regs"]) == [r.name for r in rm]
    for r in rm:
        got = svd["regs"][r.name]
        assert (got["offset"], got["access"], got["reset"], got["size"], got["signed"]) == (
            r.offset,
            SVD_ACCESS[r.access],
            r.reset,
            32,
            r.signed,
        ), r.name
        assert got["fields"] == {
            f.name: (f.lsb, f.width, SVD_ACCESS[r.access], "oneToSet" if f.self_clearing else None) for f in r.fields
        }, r.name
    assert svd["block"] == rm.span_bytes


# ---- JSON ----------------------------------------------------------------------------------------
def test_json_round_trip_and_canonical(spec):
    for base in (None, 0x40000000):
        text = regdesc.regmap_json(spec, "dsgen", base_address=base, banner=("a", "b"))
        assert RegisterMap.from_json(text) == spec.regmap
        assert RegisterMap.from_json(json.loads(text)) == spec.regmap
        meta = regmap_json_meta(text)
        assert meta["base_address"] == base and meta["spec_hash"] == spec.spec_hash
        assert RegisterMap.from_json(text).to_json(**meta) == text  # identical text again
        doc = json.loads(text)
        assert json.dumps(doc, indent=2, sort_keys=True) + "\n" == text
        assert doc["dsgen_version"] == spec.dsgen_version and doc["span_bytes"] == spec.regmap.span_bytes
        assert ("base_address" in doc) == (base is not None)
        for rd, r in zip(doc["registers"], spec.regmap):
            assert (rd["name"], rd["offset"], rd["access"], rd["reset"]) == (r.name, r.offset, r.access, r.reset)
            assert rd.get("address") == (None if base is None else base + r.offset)
            assert [(f["bit_offset"], f["bit_width"], f["access"], f["self_clearing"]) for f in rd["fields"]] == [
                (f.lsb, f.width, r.access, f.self_clearing) for f in r.fields
            ]


def _edit(text: str, fn) -> str:
    doc = json.loads(text)
    fn(doc)
    return json.dumps(doc)


@pytest.mark.parametrize(
    "edit,match",
    [
        (lambda d: d.update(format_version=2), "format_version"),
        (lambda d: d.update(format="csr"), "format"),
        (lambda d: d.update(extra=1), "unknown"),
        (lambda d: d["registers"][0].pop("reset"), "missing"),
        (lambda d: d["registers"][0].update(offset=True), "expected an integer"),
        (lambda d: d["registers"][5]["fields"][0].update(access="RW"), "differs from its register"),
        (lambda d: d["registers"][1].update(address=0x43C00008), "base_address"),
        (lambda d: d.update(span_bytes=256), "span_bytes"),
        (lambda d: d.update(spec_hash="0" * 64), "SPEC_HASH"),
        (lambda d: d.update(dsgen_version="9.9.9"), "VERSION"),
        (lambda d: d["registers"][1].update(offset=0, address=DEFAULT_BASE_ADDRESS), "share offset"),
        (lambda d: d.update(base_address=0x43C00004), "aligned"),
    ],
)
def test_json_errors(default_spec, edit, match):
    text = regdesc.regmap_json(default_spec, "dsgen", base_address=DEFAULT_BASE_ADDRESS)
    with pytest.raises(SpecError, match=match):
        RegisterMap.from_json(_edit(text, edit))
    with pytest.raises(SpecError, match="not JSON"):
        RegisterMap.from_json("{")


# ---- SVD -----------------------------------------------------------------------------------------
def test_svd_round_trip(spec):
    files = regdesc.register_descriptions(spec, "acc0", base_address=0x40000000)
    text = files["acc0.svd"]
    assert regdesc.register_descriptions(spec, "acc0", base_address=0x40000000)["acc0.svd"] == text  # byte-stable
    dev = regdesc.parse_svd(text)
    assert dev.regmap == spec.regmap == regdesc.svd_to_regmap(text)
    assert (dev.name, dev.peripheral, dev.base_address, dev.version, dev.spec_hash) == (
        "acc0",
        "ACC0",
        0x40000000,
        spec.dsgen_version,
        spec.spec_hash,
    )
    assert dev.block_size == spec.regmap.span_bytes
    assert_svd_matches(read_svd(text), spec.regmap)
    # and the JSON of the same folder holds the same map
    assert RegisterMap.from_json(files[regdesc.REGMAP_JSON]) == dev.regmap


#: Child order of the CMSIS-SVD 1.3 schema's sequences (CMSIS-SVD.xsd), for the elements written.
SCHEMA_ORDER = {
    "device": [
        "vendor",
        "vendorID",
        "name",
        "series",
        "version",
        "description",
        "licenseText",
        "cpu",
        "headerSystemFilename",
        "headerDefinitionsPrefix",
        "addressUnitBits",
        "width",
        "size",
        "access",
        "protection",
        "resetValue",
        "resetMask",
        "peripherals",
        "vendorExtensions",
    ],
    "peripheral": [
        "name",
        "version",
        "description",
        "alternatePeripheral",
        "groupName",
        "prependToName",
        "appendToName",
        "headerStructName",
        "disableCondition",
        "baseAddress",
        "size",
        "access",
        "protection",
        "resetValue",
        "resetMask",
        "addressBlock",
        "interrupt",
        "registers",
    ],
    "addressBlock": ["offset", "size", "usage", "protection"],
    "register": [
        "name",
        "displayName",
        "description",
        "alternateGroup",
        "addressOffset",
        "size",
        "access",
        "protection",
        "resetValue",
        "resetMask",
        "dataType",
        "modifiedWriteValues",
        "writeConstraint",
        "readAction",
        "fields",
    ],
    "field": [
        "name",
        "description",
        "bitOffset",
        "bitWidth",
        "access",
        "modifiedWriteValues",
        "writeConstraint",
        "readAction",
        "enumeratedValues",
    ],
}
REQUIRED = {
    "device": {"name", "version", "description", "addressUnitBits", "width", "peripherals"},
    "peripheral": {"name", "baseAddress"},
    "addressBlock": {"offset", "size", "usage"},
    "register": {"name", "addressOffset"},
    "field": {"name", "bitOffset"},
}
SCALED = re.compile(r"[+]?(0x|0X|#)?[0-9a-fA-F]+[kmgtKMGT]?$")


def test_svd_follows_the_1_3_schema(default_spec):
    text = regdesc.register_descriptions(default_spec, "dsgen")["dsgen.svd"]
    assert text.startswith('<?xml version="1.0" encoding="utf-8"?>\n<!--\n')
    head = "\n".join(text.splitlines()[:8])
    assert "DO NOT EDIT" in head and default_spec.spec_hash in head
    root = ET.fromstring(text)
    assert root.get("schemaVersion") == "1.3"
    assert root.get("{http://www.w3.org/2001/XMLSchema-instance}noNamespaceSchemaLocation") == "CMSIS-SVD.xsd"
    for el in root.iter():
        if el.tag in SCHEMA_ORDER:
            tags = [c.tag for c in el]
            order = SCHEMA_ORDER[el.tag]
            assert set(tags) <= set(order), (el.tag, tags)
            assert tags == sorted(tags, key=order.index), (el.tag, tags)
            assert REQUIRED[el.tag] <= set(tags), el.tag
            assert len(tags) == len(set(tags)), el.tag
        if el.tag in ("name",):
            assert re.fullmatch(r"[_A-Za-z][_A-Za-z0-9]*", el.text), el.text
        if el.tag in (
            "addressOffset",
            "baseAddress",
            "resetValue",
            "resetMask",
            "bitOffset",
            "bitWidth",
            "offset",
            "addressUnitBits",
            "width",
        ) or (el.tag == "size" and el.text):
            assert SCALED.match(el.text), (el.tag, el.text)
        if el.tag == "description":
            assert el.text and all(ord(c) < 256 for c in el.text)
        if el.tag == "access":
            assert el.text in ("read-only", "write-only", "read-write")
    assert [root.findtext(t) for t in ("addressUnitBits", "width", "size", "resetValue", "resetMask")] == [
        "8",
        "32",
        "32",
        "0x00000000",
        "0xFFFFFFFF",
    ]
    assert root.findtext("peripherals/peripheral/baseAddress") == f"0x{DEFAULT_BASE_ADDRESS:08X}"
    assert root.findtext("peripherals/peripheral/addressBlock/usage") == "registers"
    control = [r for r in root.iter("register") if r.findtext("name") == "CONTROL"][0]
    for f in control.iter("field"):  # self-clearing write-1 pulses
        assert (f.findtext("access"), f.findtext("modifiedWriteValues")) == ("write-only", "oneToSet")
    assert root.find(".//readAction") is None  # no register has a read side effect
    assert root.findtext("vendorExtensions/dsgen/constantRegisters").split() == [
        r.name for r in default_spec.regmap if r.constant
    ]


def _svd_edit(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text
    return text.replace(old, new, count)


def test_svd_parse_errors(default_spec):
    text = regdesc.register_descriptions(default_spec, "dsgen")["dsgen.svd"]
    cases = [
        (_svd_edit(text, "<modifiedWriteValues>oneToSet", "<modifiedWriteValues>oneToClear"), "oneToClear"),
        (
            _svd_edit(
                text,
                "<access>write-only</access>\n              <modifiedWriteValues>",
                "<access>read-write</access>\n              <modifiedWriteValues>",
            ),
            "differs from its register",
        ),
        (
            _svd_edit(
                text, "<size>32</size>\n          <access>read-only", "<size>16</size>\n          <access>read-only"
            ),
            "size 16",
        ),
        (_svd_edit(text, "<dataType>int32_t", "<dataType>int16_t"), "dataType"),
        (_svd_edit(text, "<addressOffset>0x04<", "<addressOffset>0x00<"), "share offset"),
        (_svd_edit(text, "</peripheral>", "</peripheral><peripheral><name>X</name></peripheral>"), "2 peripherals"),
        (_svd_edit(text, "<constantRegisters>ID", "<constantRegisters>NOPE ID"), "NOPE"),
        (_svd_edit(text, "<size>0x80</size>", "<size>0x40</size>"), "outside the address block"),
        (text[:-20], "well-formed"),
    ]
    for bad, match in cases:
        with pytest.raises(SpecError, match=match):
            regdesc.parse_svd(bad)


def test_svd_inherits_properties_and_reads_other_bit_styles(default_spec):
    text = regdesc.register_descriptions(default_spec, "dsgen")["dsgen.svd"]
    # a register without its own size/resetMask inherits the device's; lsb/msb and bitRange styles
    t = text.replace("<size>32</size>\n          <access>", "<access>")
    t = t.replace("<bitOffset>8</bitOffset>\n              <bitWidth>8</bitWidth>", "<lsb>8</lsb><msb>15</msb>")
    t = t.replace("<bitOffset>16</bitOffset>\n              <bitWidth>8</bitWidth>", "<bitRange>[23:16]</bitRange>")
    assert regdesc.svd_to_regmap(t) == default_spec.regmap
    assert [regdesc.svd_int(s) for s in ("0x1F", "31", "#11111", "4k")] == [31, 31, 31, 4096]


# ---- against the VHDL decoder and the C header ------------------------------------------------------
def decoder_of(axi_vhd: str) -> dict:
    """What the emitted ``anfis_axi.vhd`` decodes: word -> (name, access) from ``resp_f``'s case labels,
    words with a read image (``word_f``), words with a write case (``p_write``), the others' answer."""
    resp = re.search(r"function resp_f.*?end function resp_f;", axi_vhd, re.DOTALL).group(0)
    labels = {int(w): (n, a) for w, n, a in re.findall(r"when (\d+) =>  -- (\w+) (RO|RW|WO)\n", resp)}
    write_ok = {int(w) for w in re.findall(r"when (\d+) =>  -- \w+ \w+\n\s+return resp_okay_c;", resp)}
    others = re.search(r"when others =>\s+return (\w+);", resp).group(1)
    word_f = re.search(r"function word_f.*?end function word_f;", axi_vhd, re.DOTALL).group(0)
    read_img = {int(w) for w, body in re.findall(r"when (\d+) =>  -- \w+\n((?:\s+w_v\(.*\n)+)", word_f)}
    p_write = re.search(r"p_write : process.*?end process p_write;", axi_vhd, re.DOTALL).group(0)
    writes = {int(w) for w in re.findall(r"when (\d+) =>  -- \w+\n", p_write)}
    return {"labels": labels, "write_ok": write_ok, "others": others, "read": read_img, "write": writes}


def test_svd_and_json_agree_with_the_vhdl_decoder(spec):
    files = render_design(spec, "dsgen")
    svd = read_svd(files["dsgen.svd"])
    rm_json = RegisterMap.from_json(files[regdesc.REGMAP_JSON])
    assert rm_json == regdesc.svd_to_regmap(files["dsgen.svd"]) == spec.regmap
    dec = decoder_of(files["anfis_axi.vhd"])
    words = {r["offset"] // 4: (name, r["access"]) for name, r in svd["regs"].items()}
    assert dec["labels"] == {w: (n, {v: k for k, v in SVD_ACCESS.items()}[a]) for w, (n, a) in words.items()}
    assert dec["others"] == "resp_slverr_c"  # every address not in the SVD answers SLVERR
    assert dec["write_ok"] == dec["write"] == {w for w, (_, a) in words.items() if a != "read-only"}
    assert dec["read"] == {w for w, (_, a) in words.items() if a != "write-only"}
    # the decoder covers exactly the SVD's address block
    pkg = files["dsgen_pkg.vhd"]
    bits = int(re.search(r"constant axi_addr_width_c : \w+ := (\d+);", pkg).group(1))
    assert 1 << bits == svd["block"]
    # and the IR the template renders (the _register_binding of every register)
    for b in build_design(spec, "dsgen").axi["registers"]:
        reg = svd["regs"][b["name"]]
        assert (b["offset"], SVD_ACCESS[b["access"]]) == (reg["offset"], reg["access"])
        assert b["writable"] == (reg["access"] != "read-only") and bool(b["read"]) == (reg["access"] != "write-only")
        # the bits the decoder drives on a read lie in the SVD's fields (a constant drives its
        # whole resetValue, whose bits lie in the fields)
        field_bits = {bit for lsb, w, _, _ in reg["fields"].values() for bit in range(lsb, lsb + w)}
        if b["name"] in svd["constants"]:
            assert [(f["lsb"], f["msb"]) for f in b["read"]] == [(0, 31)]
            assert {bit for bit in range(32) if reg["reset"] >> bit & 1} <= field_bits
        else:
            assert {bit for f in b["read"] for bit in range(f["lsb"], f["msb"] + 1)} <= field_bits
        by_lsb = {lsb: (w, mwv) for lsb, w, _, mwv in reg["fields"].values()}
        for f in b["write"]:  # a written slice is a whole field; a pulse is a oneToSet (self-clearing) field
            assert by_lsb[f["lsb"]][0] == f["msb"] - f["lsb"] + 1
            assert f["pulse"] == (by_lsb[f["lsb"]][1] == "oneToSet")


def hw_h_macros(text: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2), 0) for m in re.finditer(r"#define (\w+)\s+(0x[0-9A-F]+|\d+)u\b", text)}


def test_c_header_and_board_address_agree_with_the_svd(default_spec):
    base = 0x40000000
    files = render_c(default_spec, None, CAppOptions(board=BoardOptions(base_address=base)))
    svd = read_svd(files["dsgen.svd"])
    assert svd["base"] == base and regmap_json_meta(files[regdesc.REGMAP_JSON])["base_address"] == base
    assert RegisterMap.from_json(files[regdesc.REGMAP_JSON]) == regdesc.svd_to_regmap(files["dsgen.svd"])
    macros = hw_h_macros(files["src/dsgen_hw.h"])
    offsets = {k[len("DSGEN_") : -len("_OFFSET")]: v for k, v in macros.items() if k.endswith("_OFFSET")}
    assert offsets == {name: r["offset"] for name, r in svd["regs"].items()}
    assert macros["DSGEN_SPAN_BYTES"] == svd["block"]
    for name, r in svd["regs"].items():
        if f"DSGEN_{name}_VALUE" in macros:
            assert macros[f"DSGEN_{name}_VALUE"] == r["reset"]
        for fname, (lsb, width, _, _) in r["fields"].items():
            if width < 32:
                assert macros[f"DSGEN_{name}_{fname.upper()}_SHIFT"] == lsb
                assert macros[f"DSGEN_{name}_{fname.upper()}_MASK"] == ((1 << width) - 1) << lsb
    assert {n for n, r in svd["regs"].items() if f"DSGEN_{n}_VALUE" in macros} == {
        r.name for r in default_spec.regmap if r.constant
    }
    xpar = hw_h_macros(files["bsp/xparameters.h"].replace("U\n", "u\n"))
    assert xpar["XPAR_DSGEN_0_S_AXI_BASEADDR"] == base
    assert xpar["XPAR_DSGEN_0_S_AXI_HIGHADDR"] == base + svd["block"] - 1


# ---- the emitted folders -----------------------------------------------------------------------------
def test_emitted_folders_carry_both_descriptions(default_spec, tmp_path: Path):
    emit_vhdl(default_spec, tmp_path / "vhdl", design="acc0")
    listed = manifest_mod.read_manifest(tmp_path / "vhdl" / manifest_mod.MANIFEST_NAME)
    assert {"regmap.json", "acc0.svd"} <= set(listed)
    svd = (tmp_path / "vhdl" / "acc0.svd").read_text()
    assert regdesc.parse_svd(svd).peripheral == "ACC0"
    assert "base_address" not in json.loads((tmp_path / "vhdl" / "regmap.json").read_text())
    # verify's byte-for-byte check covers them: an edited SVD is found
    expected = render_design(default_spec, "acc0")
    assert compare_with_render(tmp_path / "vhdl", expected) == []
    (tmp_path / "vhdl" / "acc0.svd").write_text(svd.replace("<addressOffset>0x18<", "<addressOffset>0x1C<"))
    (finding,) = compare_with_render(tmp_path / "vhdl", expected)
    assert finding.path == "acc0.svd"
    c_files = render_c(default_spec, None)
    assert regdesc.parse_svd(c_files["dsgen.svd"]).base_address == DEFAULT_BASE_ADDRESS
    assert regmap_json_meta(c_files["regmap.json"])["base_address"] == DEFAULT_BASE_ADDRESS
