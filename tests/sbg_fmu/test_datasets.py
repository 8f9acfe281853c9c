"""Data files: provenance, the Table 9 correction, validation that reports every problem."""
import json
import math

import numpy as np
import pytest

from sbg_fmu import datasets

INCH = 0.0254


def _raw_rows(path):
    rows = [l for l in path.read_text().splitlines() if l and not l.startswith(("#", "step"))]
    return np.array([[float(c) for c in r.split(",")[1:]] for r in rows])


def test_paper_tables_have_21_rows_and_one_mesh_period_of_20_steps():
    data = datasets.load("paper_tables_gte")
    assert data.forward.shape == (20, 10) and data.reverse.shape == (20, 10)
    for name in ("forward.csv", "reverse.csv"):
        raw = _raw_rows(datasets.DATA_ROOT / "paper_tables_gte" / name)
        assert raw.shape == (21, 10)
        np.testing.assert_array_equal(raw[0], raw[-1])


def test_table9_row1_is_corrected_only_in_the_two_misprinted_signs():
    # As printed in the paper, Table 9 row 1 reads a4 = +1.0e-21 and a6 = +4.4e-15;
    # row 21 reads -1.0e-21 and -4.4e-15 and is otherwise identical.
    raw = _raw_rows(datasets.DATA_ROOT / "paper_tables_gte" / "reverse.csv")
    printed_row1 = raw[20].copy()
    printed_row1[[3, 5]] *= -1.0
    differs = np.nonzero(raw[0] != printed_row1)[0]
    assert list(differs) == [3, 5]
    text = (datasets.DATA_ROOT / "paper_tables_gte" / "reverse.csv").read_text()
    assert "minus signs lost" in text


def test_every_parameter_carries_a_source_tag():
    data = datasets.load("paper_tables_gte")
    for key, source in data.sources.items():
        assert source.startswith(("Table", "Sec.", "derived:", "assumed:")), key


def test_derived_mean_radii_follow_from_tables_4_and_5():
    # r = N / (2 Pd) * (A0 - F/2) / A0 with Pd = 5.141 1/in, A0 = 3.691 in, F = 1.0 in
    data = datasets.load("paper_tables_gte")
    for teeth, key in ((12, "mean_radius_pinion"), (36, "mean_radius_gear")):
        expected = teeth / (2 * 5.141) * (3.691 - 0.5) / 3.691 * INCH
        assert data[key] == pytest.approx(expected, rel=1e-6)
    assert data["mean_radius_pinion"] == pytest.approx(25.63e-3, abs=0.01e-3)
    assert data["mean_radius_gear"] == pytest.approx(76.88e-3, abs=0.01e-3)


def test_derived_inertias_give_the_papers_natural_frequency():
    # omega_n = sqrt(k0 / m_eq), m_eq = ((r_p a)^2/I_p + (r_g a)^2/I_g)^-1 (Eq. 11-12)
    from sbg_fmu import Model, ModelConfig
    model = Model(ModelConfig(stiffness_model="average"))
    assert math.sqrt(model.mesh.k_mean / model.gear.m_eq) == pytest.approx(19714.0, rel=1e-4)


def test_a_copied_data_set_loads_from_a_folder_path_like_the_bundled_one(dataset_copy):
    folder = dataset_copy("paper_tables_gte")
    copy, original = datasets.load(folder), datasets.load("paper_tables_gte")
    np.testing.assert_array_equal(copy.forward, original.forward)
    assert copy.values == original.values


def test_unknown_data_set_names_the_bundled_ones():
    with pytest.raises(datasets.DataSetError, match="unknown data set 'nope'.*paper"):
        datasets.load("nope")


def test_validation_reports_every_problem_with_file_and_line(dataset_copy):
    folder = dataset_copy("paper_tables_gte")
    forward = folder / "forward.csv"
    lines = forward.read_text().splitlines()
    data_lines = [i for i, l in enumerate(lines) if l and l[0].isdigit()]
    bad = data_lines[3]
    lines[bad] = lines[bad].replace(lines[bad].split(",")[4], "nan", 1)
    del lines[data_lines[7]]
    forward.write_text("\n".join(lines) + "\n")
    reverse = folder / "reverse.csv"
    rev_lines = reverse.read_text().splitlines()
    header = next(i for i, l in enumerate(rev_lines) if l.startswith("step"))
    rev_lines[header] = rev_lines[header].replace(",a10", ",a_ten")
    reverse.write_text("\n".join(rev_lines) + "\n")
    meta = json.loads((folder / "parameters.json").read_text())
    del meta["parameters"]["damping_ratio"]
    meta["parameters"]["half_backlash"]["value"] = float("inf")
    (folder / "parameters.json").write_text(json.dumps(meta, indent=1).replace("Infinity", "1e999"))
    with pytest.raises(datasets.DataSetError) as info:
        datasets.load(folder)
    problems = info.value.problems
    text = "\n".join(problems)
    assert f"forward.csv:{bad + 1}: non-finite value" in text
    assert "forward.csv: need an odd number" in text
    assert "reverse.csv" in text and "header must be" in text and "a10" in text
    assert "missing parameter 'damping_ratio'" in text
    assert "'half_backlash' has non-finite" in text
    assert len(problems) >= 5


def test_last_row_must_repeat_the_first(dataset_copy):
    folder = dataset_copy("paper_tables_gte")
    path = folder / "reverse.csv"
    lines = path.read_text().splitlines()
    first = next(i for i, l in enumerate(lines) if l.startswith("1,"))
    # restore the paper's misprint: the raw Table 9 row 1 does not equal row 21
    lines[first] = lines[first].replace("-1.0e-21", "1.0e-21").replace("-4.4e-15", "4.4e-15")
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(datasets.DataSetError, match="last mesh step must equal the first"):
        datasets.load(folder)


@pytest.mark.parametrize("old,new", [("paper", "paper_tables_gte"), ("paper_gte_reversed", "paper_study_gte")])
def test_a_former_data_set_name_loads_the_renamed_set_with_a_deprecation_warning(old, new):
    with pytest.warns(DeprecationWarning, match=f"now called '{new}'"):
        data = datasets.load(old)
    assert data.name == new
    np.testing.assert_array_equal(data.forward, datasets.load(new).forward)
    assert data.values == datasets.load(new).values and data.options == datasets.load(new).options
