"""model.json: round trip, canonical bytes, and rejection of malformed or incompatible files."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from dsgen.anfis.params import AnfisParams
from dsgen.errors import ModelFileError
from dsgen.model_file import SCHEMA, SCHEMA_VERSION, load_model, save_model


def make_doc(n: int = 3, m: int = 3, k: int = 3) -> dict:
    rng = np.random.default_rng(1)
    clusters = []
    for _ in range(k):
        p = AnfisParams(
            a=rng.uniform(0.1, 0.3, (n, m)),
            b=rng.uniform(1, 3, (n, m)),
            e=rng.uniform(0, 1, (n, m)),
            c=rng.normal(size=m**n),
        )
        clusters.append(p.to_dict())
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "dsgen_version": "0.1.0",
        "features": {
            "names": ["thw_rms", "teth", "tith"][:n],
            "norm_lo": [0.0] * n,
            "norm_hi": [1.0] * n,
            "thw_star_s": 1.5,
            "premises": {"max_range_m": 120.0},
        },
        "anfis": {"n_inputs": n, "n_mfs": m, "clusters": clusters},
        "planes": [{"coefficients": [0.5, 0.8, -0.3], "min_thw_s": 1.0, "points": []} for _ in range(k)],
    }


def test_round_trip_and_canonical_bytes(tmp_path):
    doc = make_doc()
    path = tmp_path / "model.json"
    saved = save_model(doc, path)
    first = path.read_bytes()
    loaded = load_model(path)
    assert loaded.n_clusters == 3 and loaded.n_inputs == 3 and loaded.n_mfs == 3
    for a, b in zip(saved.anfis, loaded.anfis):
        for f in "abec":
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    save_model(json.loads(first), path)
    assert path.read_bytes() == first
    assert loaded.file_sha256 and len(loaded.file_sha256) == 64


def _mutate(doc, path, value):
    node = doc
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


@pytest.mark.parametrize(
    "path, value, words",
    [
        (("schema",), "other", "not a dsgen model file"),
        (("schema_version",), 99, "incompatible schema_version 99"),
        (("anfis",), KeyError, "field 'anfis': missing"),
        (("anfis", "n_inputs"), 0, "field 'anfis.n_inputs': expected an integer"),
        (("anfis", "clusters", 1, "c"), [0.0] * 26, "field 'anfis.clusters[1].c': expected a list of 27 entries"),
        (
            ("anfis", "clusters", 0, "b"),
            [[1, 1, -1], [1, 1, 1], [1, 1, 1]],
            "anfis.clusters[0].b[0][2]': expected 0.001 <= value <= 1000, got -1",
        ),
        (
            ("anfis", "clusters", 2, "a"),
            [[0, 1, 1], [1, 1, 1], [1, 1, 1]],
            "a[0][0]': expected 1e-6 <= |value| <= 1e6, got 0",
        ),
        (("anfis", "clusters", 0, "e"), [[0, "x", 1], [1, 1, 1], [1, 1, 1]], "expected a finite number"),
        (
            ("features", "norm_hi"),
            [0.0, 1.0, 1.0],
            "norm_hi[0]': expected norm_hi - norm_lo >= 1e-6, got norm_hi 0 with norm_lo 0",
        ),
        (("planes",), [], "one plane per cluster"),
    ],
)
def test_malformed_files_are_rejected_with_the_field(tmp_path, path, value, words):
    doc = _mutate(copy.deepcopy(make_doc()), path, value)
    p = tmp_path / "model.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(ModelFileError) as exc:
        load_model(p)
    assert words in str(exc.value)
    assert str(exc.value).startswith(str(p))


def test_not_json_and_missing(tmp_path):
    p = tmp_path / "model.json"
    p.write_text("{ nope")
    with pytest.raises(ModelFileError, match="not valid JSON"):
        load_model(p)
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "missing.json")


def test_save_refuses_invalid_document_and_writes_nothing(tmp_path):
    doc = make_doc()
    doc["anfis"]["clusters"][0]["c"] = [float("nan")] * 27
    p = tmp_path / "model.json"
    with pytest.raises((ModelFileError, ValueError)):
        save_model(doc, p)
    assert not p.exists()
    assert list(tmp_path.iterdir()) == []
