"""docs/ says what the program does: its reference table is what the model computes, its
effect table is the library, its measurement example reads and its diagnosis fields are what a
diagnosis returns (the example gait file is checked by env/tests/cli.rs)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import inchworm
from inchworm import diagnostics as dg

DOCS = Path(__file__).resolve().parent.parent / "docs"


def table_rows(text: str, header_start: str) -> list[list[str]]:
    """The body rows of the Markdown table whose header row starts with ``header_start``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def test_the_reference_table_is_what_the_model_computes():
    rows = table_rows((DOCS / "model.md").read_text(encoding="utf-8"), "| voltages V1..V5")
    assert len(rows) >= 10
    model = inchworm.Model()
    for volts, peak, contraction, _ in rows:
        v = [float(x) for x in volts.split(",")]
        shape = json.loads(model.shape_json(v))
        # docs/model.md: "The program reproduces every row to within 0.001 cm".
        assert abs(shape["peak_height_cm"] - float(peak)) <= 0.001, (volts, shape["peak_height_cm"])
        if contraction:
            assert abs(shape["contraction_cm"] - float(contraction)) <= 0.001, (volts, shape["contraction_cm"])


def test_the_section_numbers_are_the_default_robots():
    text = (DOCS / "model.md").read_text(encoding="utf-8")
    # EI, gamma and q of the embedded robot as the model derives them (reference.json's values).
    for shown in ("5.038·10⁻³ N·m²", "3.633·10⁻³ 1/(m·V)", "0.4708 N/m", "24 g"):
        assert shown in text


def test_the_effect_table_is_the_library():
    text = (DOCS / "effects.md").read_text(encoding="utf-8")
    rows = {r[0].strip("`"): r for r in table_rows(text, "| effect |")}
    library = dg.library()
    assert set(rows) == {e["name"] for e in library}
    for effect in library:
        cells = rows[effect["name"]][2]
        for p in effect["params"]:
            name = p["name"]
            if re.fullmatch(r"(gain|stiffness)_[2-4]", name):
                continue  # written as `gain_1` … `gain_5`
            assert f"`{name}`" in cells, (effect["name"], name)
            lo, hi = p["prior"]
            assert f"{lo:g}…{hi:g}".replace("-", "−") in cells, (effect["name"], name, p["prior"])
            assert f"{p['plausible']:g}" in cells, (effect["name"], name, p["plausible"])


def test_the_measurement_example_reads(tmp_path):
    text = (DOCS / "measurements.md").read_text(encoding="utf-8")
    example = re.search(r"```csv\n(.*?)```", text, flags=re.S).group(1)
    path = tmp_path / "example.csv"
    path.write_text(example, encoding="utf-8")
    p = dg.predict(path)
    assert len(p["x_mm"]) == len(example.strip().splitlines()) - 1
    # The arched shot's point at mid-length is the paper arch's peak (1.413 cm).
    assert p["model_mm"][-1] == pytest.approx(14.1, abs=0.1)


def test_the_diagnosis_fields_are_documented(tmp_path):
    text = (DOCS / "diagnosis.md").read_text(encoding="utf-8")
    train, test = dg.synthesize(tmp_path, effects=["precurvature:kappa0_per_m=0.3"], shots=20, points=40)
    d = dg.diagnose(train, test)
    for key in d:
        assert f"`{key}`" in text, f"diagnosis field {key} is not in docs/diagnosis.md"
    for key in d["fitted"][0]:
        assert f"`{key}`" in text, f"effect field {key} is not in docs/diagnosis.md"

