"""ROM images (.mem, .coe), banner and manifest: exact widths, round trips, byte stability."""

import re
import shutil
import subprocess

import pytest

from dsgen.emit import banner as banner_mod
from dsgen.emit import manifest as manifest_mod
from dsgen.emit import rom
from dsgen.errors import DataError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.fixed import FixFormat


@pytest.fixture(scope="module")
def spec():
    return build_spec(trained_like_cores(n_cores=2), [0] * 3, [1] * 3, model_sha256="cd" * 32)


def test_mem_text_exact_width_and_twos_complement():
    f = FixFormat(1, 1, 2)  # 4 bits
    assert rom.mem_text([0, 1, -1, 7, -8], f) == "0000\n0001\n1111\n0111\n1000\n"
    assert rom.parse_mem("0000\n1111\n1000\n", f) == [0, -1, -8]
    assert rom.parse_mem("// a banner\n// line 2\n0000\n1111\n", f) == [0, -1]
    assert rom.mem_text([1], f, "// b\n") == "// b\n0001\n"
    with pytest.raises(ValueError):
        rom.mem_text([8], f)
    with pytest.raises(DataError, match="line 2"):
        rom.parse_mem("0000\n111\n", f)


def test_coe_text():
    f = FixFormat(1, 5, 12)  # 18 bits -> 5 hex digits
    text = rom.coe_text([0, -1, 131071, -131072], f, header="; hi\n")
    assert text.startswith("; hi\n")
    assert "memory_initialization_radix=16;\nmemory_initialization_vector=\n00000,\n3FFFF,\n1FFFF,\n20000;\n" in text
    assert rom.parse_coe(text, f) == [0, -1, 131071, -131072]


def test_rom_files_round_trip(spec):
    files = rom.rom_files(spec)
    K, n, m = spec.n_cores, spec.n_inputs, spec.n_mfs
    assert len(files) == 2 * (K * n * m + K)
    for k in range(K):
        for i in range(n):
            for j in range(m):
                text = files[rom.mu_rom_filename(k, i, j)]
                head = banner_mod.banner(spec, comment="//")
                assert text.startswith(head)  # the banner in the file, as '//' comments
                lines = text[len(head) :].splitlines()
                assert len(lines) == 1 << spec.input_bits
                assert all(len(ln) == spec.mu_fmt.width for ln in lines)
                assert tuple(rom.parse_mem(text, spec.mu_fmt)) == spec.mf_rom[k][i][j]
                assert (
                    tuple(rom.parse_coe(files[rom.mu_rom_filename(k, i, j, "coe")], spec.mu_fmt))
                    == spec.mf_rom[k][i][j]
                )
        ctext = files[rom.c_rom_filename(k)]
        assert tuple(rom.parse_mem(ctext, spec.c_fmt)) == spec.c_rom[k]
        assert tuple(rom.parse_coe(files[rom.c_rom_filename(k, "coe")], spec.c_fmt)) == spec.c_rom[k]
    assert rom.mu_rom_filename(2, 1, 0) == "mf_c2_i1_m0.mem" and rom.c_rom_filename(1) == "cons_c1.mem"
    assert any(v < 0 for v in spec.c_rom[0])  # negative consequents are exercised


def test_banner(spec):
    for style in ("--", "//", "#", ";"):
        b = banner_mod.banner(spec, comment=style)
        assert all(ln.startswith(style + " ") for ln in b.splitlines())
        assert spec.spec_hash in b and "cd" * 32 in b and "DO NOT EDIT" in b and spec.dsgen_version in b
    c = banner_mod.banner(spec, comment="/*")
    assert c.startswith("/*\n") and c.endswith(" */\n")
    assert not re.search(r"\d{4}-\d{2}-\d{2}|\d{2}:\d{2}:\d{2}", c)  # no timestamps
    with pytest.raises(ValueError):
        banner_mod.banner(spec, comment="%")


def test_write_and_manifest_byte_stable(spec, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        paths = rom.write_rom_files(spec, d)
        manifest_mod.write_manifest(spec, d, paths, kind="rom")
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir()) and manifest_mod.MANIFEST_NAME in names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes()
    entries = manifest_mod.read_manifest(a / manifest_mod.MANIFEST_NAME)
    assert len(entries) == len(names) - 1 and list(entries) == sorted(entries)
    assert manifest_mod.check_manifest(a) == []
    (a / rom.c_rom_filename(0)).write_text("0" * spec.c_fmt.width + "\n")
    assert manifest_mod.check_manifest(a) == [rom.c_rom_filename(0)]
    assert shutil.which("sha256sum"), "coreutils sha256sum is needed to check the manifest format"
    ok = subprocess.run(
        ["sha256sum", "-c", "--quiet", manifest_mod.MANIFEST_NAME], cwd=b, capture_output=True, text=True
    )
    assert ok.returncode == 0 and ok.stderr == "", ok.stdout + ok.stderr


def test_manifest_refuses_outside_files(spec, tmp_path):
    outside = tmp_path / "x.txt"
    outside.write_text("x")
    with pytest.raises(DataError, match="not inside"):
        manifest_mod.write_manifest(spec, tmp_path / "out", [outside])
