#!/usr/bin/env python3
"""MATLAB ``.fis`` files to verified hardware: one row per file (``benchmarks/fis.md``).

For each Sugeno ``.fis`` file (``examples/matlab_fis/*.fis``, the Sugeno and Mamdani examples
Octave's fuzzy-logic-toolkit ships, and any ``--fis`` given), as a user runs it:

1. **Octave**: ``dsgen fis eval``'s float output (``dsgen.fis.evaluate.evalfis``) against the
   toolkit's ``evalfis`` on random points inside the input ranges, every MF parameter inside
   its range and the range corners (one octave-cli run for every file). MATLAB's Sugeno
   systems always aggregate by sum; toolkit 0.4.6 honours a file's ``AggMethod = max``, so a
   file that says ``max`` is run in Octave with ``sum`` (MATLAB's semantics; the row says so).
   The figure is ``max |y_dsgen - y_octave| / max(1, |y_octave|)`` over all points and outputs.
2. **Import**: ``dsgen fis import`` (a refusal is reported with its message).
3. **Fixed vs float**: ``dsgen fidelity --json``: ``max |y_fixed - y_float|`` over every input
   code (up to 2**24 codes; beyond that 2**20 random codes plus corners, and the row says so),
   relative to the output range.
4. **Hardware**: per architecture ``dsgen emit-vhdl --arch A`` and ``dsgen verify --vhdl``
   (GHDL, every stage bit-exact, the AXI4-Lite bus) on ``--vectors`` vectors: latency in cycles
   and the verdict, or the architecture's refusal.
5. **C**: the accelerator's C of the spec (``dsgen.emit.c.emit_c``, the driver over the mock
   AXI, the bit-exact model) built with gcc: ``--vectors`` vectors through the driver and every
   input code through the C model.

Run: ``python benchmarks/bench_fis.py --write benchmarks/fis.md`` (about 3 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from dsgen.cli import cli  # noqa: E402
from dsgen.emit.c import emit_c  # noqa: E402
from dsgen.errors import DsgenError  # noqa: E402
from dsgen.fis.evaluate import evalfis  # noqa: E402
from dsgen.fis.model import FisModel  # noqa: E402
from dsgen.fis.octave import find_octave, octave_evalfis, octave_fis_text, probe_points  # noqa: E402
from dsgen.fis.reader import read_fis  # noqa: E402
from dsgen.quantized.design import load_spec  # noqa: E402
from dsgen.quantized.options import SpecOptions  # noqa: E402
from dsgen.verify import c_run, gcc  # noqa: E402
from dsgen.verify.vectors import make_vectors  # noqa: E402

ARCHS = ("paper", "stream", "serial")
_FOLDERS: list[Path] = []  # the files' folders, left out of the messages quoted in the table
TOOLKIT_FILES = (
    "cubic_approximator",
    "heart_disease_risk",
    "linear_tip_calculator",
    "sugeno_tip_calculator",
    "mamdani_tip_calculator",
)


@dataclass
class Row:
    """Everything measured for one file."""

    path: Path
    source: str
    model: FisModel | None = None
    read_error: str | None = None
    octave: str = "-"
    import_error: str | None = None
    fidelity: str = "-"
    arch: dict[str, str] = field(default_factory=dict)
    c: str = "-"
    seconds: float = 0.0


def _cli(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(cli, list(args))
    return res.exit_code, res.output


def _first_error(text: str) -> str:
    lines = [ln for ln in text.splitlines() if ln.startswith("error:")]
    return (lines[0] if lines else text.strip().splitlines()[-1])[len("error: ") :].strip()


def _structure(model: FisModel) -> tuple[str, str, str, str]:
    """(inputs, MFs, rules, methods) columns."""
    counts = "+".join(str(len(v.mfs)) for v in model.inputs)
    types = sorted({mf.type for v in model.inputs for mf in v.mfs})
    m = [len(v.mfs) for v in model.inputs]
    grid = len(model.rules) == int(np.prod(m)) and all(k > 0 for r in model.rules for k in r.antecedent)
    extras = []
    if any(k == 0 for r in model.rules for k in r.antecedent):
        extras.append("unused inputs")
    if any(k < 0 for r in model.rules for k in r.antecedent):
        extras.append("NOT")
    if any(r.weight != 1.0 for r in model.rules):
        extras.append("weights")
    if any(int(r.connective) == 2 for r in model.rules):
        extras.append("OR rules")
    rules = f"{len(model.rules)}, {'grid' if grid and not extras else 'list'}" + (
        f" ({', '.join(extras)})" if extras else ""
    )
    outs = sorted({mf.type for v in model.outputs for mf in v.mfs})
    methods = (
        f"{model.and_method.value} / {model.or_method.value} / {model.defuzz_method.value}; "
        f"{len(model.outputs)} output(s), {' + '.join(outs)}"
    )
    return str(model.n_inputs), f"{counts} ({', '.join(types)})", rules, methods


def _octave(rows: list[Row], work: Path, n_points: int) -> None:
    peer = find_octave()
    if peer is None:
        for row in rows:
            row.octave = "Octave or its fuzzy-logic-toolkit not installed: not compared"
        return
    rng = np.random.default_rng(1)
    systems, inputs, summed = {}, {}, {}
    for k, row in enumerate(rows):
        if row.model is None:
            continue
        model = row.model
        summed[k] = model.agg_method.value != "sum"
        as_matlab = replace(model, agg_method="sum") if summed[k] else model  # type: ignore[arg-type]
        x = probe_points(model, rng, n_points)
        inputs[k] = (as_matlab, x)
        systems[f"f{k}"] = (octave_fis_text(as_matlab), x)
    answers = octave_evalfis(peer, systems, work / "octave")
    for k, (model, x) in inputs.items():
        ans = answers[f"f{k}"]
        if ans.error is not None:
            rows[k].octave = f"Octave refuses the file: {ans.error.splitlines()[0]}"
            continue
        ours = evalfis(model, x)
        rel = float(np.max(np.abs(ours - ans.y) / np.maximum(1.0, np.abs(ans.y))))
        note = " (file's AggMethod max run as MATLAB's sum)" if summed[k] else ""
        rows[k].octave = f"{rel:.1e} on {len(x)} points{note}"


def _fidelity(model_json: Path, n_inputs: int, work: Path) -> str:
    out = work / "fidelity.json"
    code, text = _cli("fidelity", str(model_json), "--json", str(out))
    if code != 0:
        return f"failed: {_first_error(text)}"
    f = json.loads(out.read_text())
    how = "all" if f["n_codes"] == 2 ** (n_inputs * SpecOptions().input_bits) else "random"  # the default spec's
    return f"{f['max_rel_error']:.2e} ({how} {f['n_codes']:,} codes)"


def _arch(model_json: Path, arch: str, work: Path, vectors: int) -> str:
    vhdl, report = work / f"vhdl_{arch}", work / f"verify_{arch}.json"
    code, text = _cli("emit-vhdl", str(model_json), "--arch", arch, "--out", str(vhdl))
    if code != 0:
        return f"refused: {_first_error(text)}"
    t0 = time.perf_counter()
    code, text = _cli("verify", str(model_json), "--vhdl", str(vhdl), "--vectors", str(vectors), "--no-fidelity",
                      "--json", str(report))  # fmt: skip
    dt = time.perf_counter() - t0
    if code != 0 or not report.exists():
        return f"FAIL: {_first_error(text)}"
    v = json.loads(report.read_text())["vhdl"]
    verdict = "PASS" if v["passed"] and v["mismatches"] == 0 else f"FAIL ({v['mismatches']} mismatches)"
    ii = f", II {v['initiation_interval']}" if v.get("initiation_interval") else ""
    return f"{v['latency_cycles']} cycles{ii}; {verdict}, {v['vectors']} vectors, {dt:.1f} s"


def _c(model_json: Path, work: Path, vectors: int) -> str:
    spec_json = work / "spec.json"
    code, text = _cli("spec", str(model_json), "--out", str(spec_json))
    if code != 0:
        return f"refused: {_first_error(text)}"
    spec = load_spec(spec_json)
    c_dir = work / "c"
    t0 = time.perf_counter()
    try:
        emit_c(spec, None, c_dir)
        gcc.build_host(c_dir)
        vs = make_vectors(spec, vectors, seed=3)
        res = c_run.check_vectors(spec, vs.codes, c_run.run_vectors(c_dir, spec, vs.codes), vs.expected)
        ex = c_run.exhaustive(c_dir, spec) if spec.n_inputs * spec.input_bits <= 24 else None
    except DsgenError as exc:
        return f"FAIL: {exc}"
    dt = time.perf_counter() - t0
    bad = res["mismatches"] + (ex["mismatches"] if ex else 0)
    sweep = f" + all {ex['codes']:,} codes" if ex else ""
    return f"{'PASS' if bad == 0 else f'FAIL ({bad} mismatches)'}, {res['vectors']} vectors{sweep}, {dt:.1f} s"


def measure(files: list[tuple[Path, str]], vectors: int, n_points: int, work: Path) -> list[Row]:
    rows = []
    for path, source in files:
        row = Row(path, source)
        try:
            row.model = read_fis(path)
        except DsgenError as exc:
            row.read_error = str(exc)
        rows.append(row)
    _octave(rows, work, n_points)
    for k, row in enumerate(rows):
        t0 = time.perf_counter()
        here = work / f"f{k}"
        here.mkdir(parents=True, exist_ok=True)
        print(f"[{k + 1}/{len(rows)}] {row.path.name}", file=sys.stderr, flush=True)
        if row.model is None:
            row.seconds = time.perf_counter() - t0
            continue
        model_json = here / "model.json"
        code, text = _cli("fis", "import", str(row.path), "--out", str(model_json))
        if code != 0:
            row.import_error = _first_error(text)
            row.seconds = time.perf_counter() - t0
            continue
        row.fidelity = _fidelity(model_json, row.model.n_inputs, here)
        for arch in ARCHS:
            row.arch[arch] = _arch(model_json, arch, here, vectors)
        row.c = _c(model_json, here, vectors)
        row.seconds = time.perf_counter() - t0
    return rows


def _cell(text: str) -> str:
    for folder in {str(ROOT / "examples" / "matlab_fis"), *(str(p.parent) for p in _FOLDERS)}:
        text = text.replace(folder + "/", "")  # a refusal names the file; the row names its folder
    return text.replace("|", "\\|").replace("\n", " ")


def markdown(rows: list[Row], vectors: int, wall_s: float) -> str:
    peer = find_octave()
    lines = [
        "# MATLAB `.fis` files to verified VHDL and C (`benchmarks/bench_fis.py`)",
        "",
        "One row per file: its structure, `dsgen fis eval` against Octave's `evalfis`, the fixed-point",
        "error of `dsgen fis import` at the default widths (8-bit input codes), and per architecture the",
        f"latency and the GHDL verification (`dsgen verify --vhdl`, {vectors} vectors, every stage",
        "bit-exact), then the accelerator's C built by gcc. The script's docstring defines every figure.",
        "",
        "## Machine",
        "",
        f"- {describe()}",
        f"- Octave fuzzy-logic-toolkit: {peer.version if peer else 'not installed'}",
        "",
        "## Structure",
        "",
        "| file | source | inputs | MFs per input (types) | rules | AND / OR / defuzz; outputs |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row.model is None:
            lines.append(
                f"| `{row.path.name}` | {row.source} | - | - | - | read refused: {_cell(row.read_error or '')} |"
            )
            continue
        lines.append(
            f"| `{row.path.name}` | {row.source} | " + " | ".join(_cell(c) for c in _structure(row.model)) + " |"
        )
    lines += [
        "",
        "## Results",
        "",
        "| file | vs Octave evalfis (max rel. diff) | fixed vs float (max error / output range) | "
        + " | ".join(f"`{a}`" for a in ARCHS)
        + " | C (gcc) | s |",
        "|---|---|---|" + "---|" * len(ARCHS) + "---|---|",
    ]
    for row in rows:
        if row.model is None or row.import_error:
            why = row.read_error or row.import_error or ""
            lines.append(
                f"| `{row.path.name}` | {_cell(row.octave)} | import refused: {_cell(why)} |"
                + " - |" * (len(ARCHS) + 1)
                + f" {row.seconds:.1f} |"
            )
            continue
        cells = [row.octave, row.fidelity, *(row.arch[a] for a in ARCHS), row.c]
        lines.append(f"| `{row.path.name}` | " + " | ".join(_cell(c) for c in cells) + f" | {row.seconds:.1f} |")
    lines += ["", f"Total wall-clock time of the run: {wall_s / 60:.1f} min.", ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fis", type=Path, action="append", default=[], help="More .fis files (repeatable).")
    ap.add_argument("--vectors", type=int, default=1000, help="Vectors per GHDL and C verification.")
    ap.add_argument("--points", type=int, default=200, help="Random points per file for the Octave comparison.")
    ap.add_argument("--work-dir", type=Path, default=None)
    ap.add_argument("--write", type=Path, default=None, help="Write the page here (else print it).")
    args = ap.parse_args()
    files = [(p, "dsgen example") for p in sorted((ROOT / "examples" / "matlab_fis").glob("*.fis"))]
    peer = find_octave()
    if peer is not None:
        files += [(peer.toolkit / f"{n}.fis", "Octave toolkit") for n in TOOLKIT_FILES]
    files += [(p, "given") for p in args.fis]
    _FOLDERS.extend(p for p, _ in files)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.work_dir or Path(tmp)
        rows = measure(files, args.vectors, args.points, work)
    page = markdown(rows, args.vectors, time.perf_counter() - t0)
    if args.write:
        args.write.write_text(page)
        print(f"wrote {args.write}", file=sys.stderr)
    else:
        print(page)


if __name__ == "__main__":
    main()
