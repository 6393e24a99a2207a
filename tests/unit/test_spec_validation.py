"""Study-spec validation: the three invalid kinds are reported with file:line and the allowed values."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from toolkit.errors import SpecError
from toolkit.study.spec import load_study_spec, validate_text
from toolkit.study.spec_lines import key_lines
from toolkit.units import deg_to_rad

ROOT = Path(__file__).resolve().parents[2]
TRAINER = ROOT / "maneuvers" / "trainer.toml"


def _edit(text: str, old: str, new: str, nth: int = 0) -> tuple[str, int]:
    """Replace the nth line that starts with ``old``; return the text and that line's number."""
    lines = text.splitlines()
    hits = [i for i, line in enumerate(lines) if line.strip().startswith(old)]
    i = hits[nth]
    lines[i] = new
    return "\n".join(lines) + "\n", i + 1


@pytest.mark.parametrize("name", ["trainer", "c172p"])
def test_shipped_specs_are_valid(name: str) -> None:
    spec = load_study_spec(ROOT / "maneuvers" / f"{name}.toml")
    assert spec.aircraft == name
    assert len(spec.sha256) == 64
    for model in spec.models:
        assert spec.estimation_maneuvers(model), model.name
        assert spec.validation_maneuvers(model), model.name  # issue 8: validation on a maneuver not estimated


def test_degrees_become_radians_at_the_boundary() -> None:
    spec = load_study_spec(TRAINER)
    text = TRAINER.read_text()
    amp = float(re.search(r"amplitude_deg = ([0-9.]+)", text).group(1))
    assert spec.maneuvers[0].amplitude_rad == pytest.approx(deg_to_rad(amp), rel=1e-15)
    assert spec.briefing.surface_throw_rad["elevator"] == pytest.approx(deg_to_rad(20.0), rel=1e-15)


def test_hash_ignores_comments_and_layout_but_not_values() -> None:
    text = TRAINER.read_text()
    base = validate_text(text, TRAINER).sha256
    assert validate_text("# another comment\n\n" + text.replace(" = ", "   =   "), TRAINER).sha256 == base
    changed, _ = _edit(text, "master =", "master = 1")
    assert validate_text(changed, TRAINER).sha256 != base


def test_three_invalid_kinds_with_line_numbers() -> None:
    text = TRAINER.read_text()
    text, line_unknown = _edit(text, "amplitude_deg = 4.0", "amplitde_deg = 4.0")
    text, line_type = _edit(text, "repeats = 2", 'repeats = "two"')
    text, line_range = _edit(text, "amplitude_deg = 3.0", "amplitude_deg = 45.0")
    with pytest.raises(SpecError) as info:
        validate_text(text, "maneuvers/bad.toml")
    msg = str(info.value)
    assert "nothing was run" in msg
    assert f"maneuvers/bad.toml:{line_unknown}: unknown key 'amplitde_deg'" in msg
    assert "did you mean 'amplitude_deg'" in msg and "allowed keys:" in msg
    assert f"maneuvers/bad.toml:{line_type}: 'maneuvers[0].repeats' must be an integer, got string 'two'" in msg
    assert f"maneuvers/bad.toml:{line_range}: 'maneuvers[0].amplitude_deg' = 45.0 is out of range" in msg
    assert "allowed: 0 < x ≤ 30" in msg


def test_choice_error_lists_allowed_values() -> None:
    text, line = _edit(TRAINER.read_text(), 'surface = "aileron"', 'surface = "elevon"')
    with pytest.raises(SpecError, match=rf":{line}: 'maneuvers\[3\].surface' = 'elevon' is not allowed; "
                                         r"allowed values: elevator, aileron, rudder"):
        validate_text(text, TRAINER)


def test_other_axes_and_lon_gust() -> None:
    """The maneuver's other_axes (issue 4: the roll hold during pitch inputs) and the lon_gust structure."""
    text, line = _edit(TRAINER.read_text(), 'other_axes = "wings_level"', 'other_axes = "held"')
    with pytest.raises(SpecError, match=rf":{line}: 'maneuvers\[0\].other_axes' = 'held' is not allowed; "
                                         r"allowed values: free, wings_level"):
        validate_text(text, TRAINER)
    # the shipped spec flies its elevator maneuvers with the wings held and identifies lon_gust; the default is free
    spec = validate_text(TRAINER.read_text(), TRAINER)
    assert [m.other_axes for m in spec.maneuvers if m.surface == "elevator"] == ["wings_level"] * 3
    assert spec.models[0].structure == "lon_gust"
    text, _ = _edit(TRAINER.read_text(), 'other_axes = "wings_level"', "")
    text = text.replace('structure = "lon_gust"', 'structure = "lon_nonlinear"')
    spec = validate_text(text, TRAINER)
    assert spec.maneuvers[0].other_axes == "free" and spec.maneuvers[1].other_axes == "wings_level"
    assert spec.models[0].structure == "lon_nonlinear"
    # the hold moves aileron and rudder: on an aileron maneuver it would fight the input
    text, line = _edit(TRAINER.read_text(), 'surface = "aileron"', 'surface = "aileron"\nother_axes = "wings_level"')
    with pytest.raises(SpecError, match=rf":{line + 1}: other_axes = 'wings_level' holds the aileron and the rudder; "
                                         r"maneuver 'aileron_doublet' moves the aileron"):
        validate_text(text, TRAINER)


def test_unknown_table_and_missing_key() -> None:
    text = TRAINER.read_text().replace("[estimation]", "[estimations]")
    with pytest.raises(SpecError, match=r"unknown table or key 'estimations' \(did you mean 'estimation'\?\)"):
        validate_text(text, TRAINER)
    text, _ = _edit(TRAINER.read_text(), "master =", "")
    with pytest.raises(SpecError, match=r"missing key 'master' in \[seeds\]"):
        validate_text(text, TRAINER)


def test_cross_references_are_checked() -> None:
    text, line = _edit(TRAINER.read_text(), 'maneuvers = ["aileron_doublet"',
                       'maneuvers = ["aileron_doublet", "elevator_3211", "rudder_doublet_check"]')
    with pytest.raises(SpecError, match=rf":{line}: maneuver 'elevator_3211' moves the elevator; a lat_gust"):
        validate_text(text, TRAINER)
    text, line = _edit(TRAINER.read_text(), 'primary = ["Lp"', 'primary = ["Lp", "Cmq"]')
    with pytest.raises(SpecError, match=rf":{line}: 'Cmq' is not a parameter of a lat_gust model"):
        validate_text(text, TRAINER)


def test_toml_syntax_error_names_the_file() -> None:
    with pytest.raises(SpecError, match=r"bad.toml: not valid TOML: .*line 2"):
        validate_text("[study]\naircraft = \n", "bad.toml")


def test_key_lines_follow_arrays_of_tables_and_multiline_values() -> None:
    text = "[a]\nx = [\n 1,\n 2]\ny = 3 # c\n[[m]]\nk = 1\n[[m]]\nk = 2\n[m.sub]\nz = 'a=b'\n"
    lines = key_lines(text)
    assert lines[("a", "x")] == 2 and lines[("a", "y")] == 5
    assert lines[("m", 0, "k")] == 7 and lines[("m", 1, "k")] == 9
    assert lines[("m", 1, "sub", "z")] == 11


def test_docs_list_every_schema_key() -> None:
    """docs/study.md carries the schema: every table and key of the validator appears there."""
    from toolkit.study.schema import SCHEMA

    doc = (ROOT / "docs" / "study.md").read_text(encoding="utf-8")
    for table, keys in SCHEMA.items():
        assert f"[{table}]" in doc, table
        for key in keys:
            assert f"`{key}`" in doc, f"{table}.{key}"


# ---------------------------------------------------------------------------------------------- priors (issue 8)
def test_shipped_specs_state_the_structure_default_priors() -> None:
    """The lon priors in the shipped specs are exactly the structure's defaults (same estimates as without them)."""
    from toolkit.study.registry import PRIOR_REL_STD
    from toolkit.study.structures import LON_PRIORS

    for name in ("trainer", "c172p"):
        spec = load_study_spec(ROOT / "maneuvers" / f"{name}.toml")
        lon = next(m for m in spec.models if m.name == "longitudinal").priors  # lon_gust (trainer), lon_nonlinear
        assert lon is not None and tuple(p.name for p in lon) == LON_PRIORS
        assert all(p.source == "prediction" and p.rel_std == PRIOR_REL_STD and p.std is None for p in lon)
        assert next(m for m in spec.models if m.name == "lateral").priors == ()


def test_absent_priors_mean_the_defaults_and_typed_values_resolve() -> None:
    from toolkit.study.priors import PriorSpec

    text = TRAINER.read_text()
    start = text.index("[models.priors]")
    stop = text.index("[[models]]", start)
    spec = validate_text(text[:start] + text[stop:], TRAINER)
    assert spec.models[0].priors is None  # the structure's defaults apply (study.structures)
    typed = text[:start] + "[models.priors]\nCmde = { value = -1.1, std = 0.2 }\nCmq = { rel_std = 0.5 }\n" \
        + text[stop:]
    cmde, cmq = validate_text(typed, TRAINER).models[0].priors
    assert cmde == PriorSpec("Cmde", "value", -1.1, 0.2, None)
    assert cmq == PriorSpec("Cmq", "prediction", None, None, 0.5)
    assert cmde.resolve({}) == (-1.1, 0.2)
    assert cmq.resolve({"Cmq": -12.0}) == (-12.0, 6.0)
    assert cmq.resolve({}) is None and cmq.resolve({"Cmq": 0.0}) is None  # no prediction: no prior
    # a typed prior on a parameter's value changes the hash; the priors table is part of the validated content
    assert validate_text(typed, TRAINER).sha256 != validate_text(text, TRAINER).sha256


def test_prior_errors_name_the_parameter_and_the_line() -> None:
    text = TRAINER.read_text()
    text, l_name = _edit(text, "Cmadot = {", 'Cmadott = { source = "prediction", rel_std = 0.3 }')
    text, l_both = _edit(text, "CLadot = {", 'CLadot = { source = "prediction", rel_std = 0.3, std = 0.5 }')
    text, l_range = _edit(text, "CLq = {", "CLq = { value = 3.0, std = -1.0 }")
    text, l_lat = _edit(text, "priors = {}", 'priors = { Clp = { value = -0.4, std = 0.1 } }')
    with pytest.raises(SpecError) as info:
        validate_text(text, "maneuvers/bad.toml")
    msg = str(info.value)
    assert (f"maneuvers/bad.toml:{l_name}: prior on 'Cmadott': not a parameter of a lon_gust model "
            "(did you mean 'Cmadot'?); allowed values: CD0,") in msg
    assert f"maneuvers/bad.toml:{l_both}: 'models[0].priors.CLadot' needs exactly one of 'std'" in msg
    assert f"maneuvers/bad.toml:{l_range}: 'models[0].priors.CLq.std' = -1.0 is out of range; allowed: 0 < x" in msg
    # the lateral structures are dimensional: Clp (non-dimensional) is not one of its parameters, Lp is
    assert f"maneuvers/bad.toml:{l_lat}: prior on 'Clp': not a parameter of a lat_gust model" in msg
    assert "Lp, Lr" in msg and "by_ay" in msg


@pytest.mark.parametrize(("entry", "message"), [
    ('{ source = "value", std = 0.1 }', "source 'value' needs 'value'"),
    ('{ source = "prediction", value = 1.0, std = 0.1 }', "'value' is given but source is 'prediction'"),
    ('{ source = "handbook", std = 0.1 }', "'handbook' is not allowed; allowed values: prediction, value"),
    ("{ value = nan, std = 0.1 }", "must be a finite number"),
    ("0.3", "must be a table such as"),
    ('{ value = 1.0, sigma = 0.1 }', "unknown key 'sigma'"),
])
def test_prior_entry_forms(entry: str, message: str) -> None:
    text, line = _edit(TRAINER.read_text(), "CLq = {", f"CLq = {entry}")
    with pytest.raises(SpecError, match=rf":{line}: .*{re.escape(message)}"):
        validate_text(text, TRAINER)


def test_bias_prior_must_be_typed() -> None:
    text, line = _edit(TRAINER.read_text(), "priors = {}", 'priors = { by_ay = { rel_std = 0.3 } }')
    with pytest.raises(SpecError, match=rf":{line}: .*no value for the bias 'by_ay'"):
        validate_text(text, TRAINER)
    ok, _ = _edit(TRAINER.read_text(), "priors = {}", 'priors = { by_ay = { value = 0.0, std = 0.05 } }')
    assert validate_text(ok, TRAINER).models[1].priors[0].resolve({}) == (0.0, 0.05)


def test_prior_parameters_are_the_structure_parameters() -> None:
    """The names a prior may take are the model's own parameters, built from a trim point."""
    from toolkit.study.blocks import LAT_DERIVATIVES, LON_PARAMETERS
    from toolkit.study.spec import model_parameters
    from toolkit.study.structures import LAT_BIASES

    assert model_parameters("lon_nonlinear") == LON_PARAMETERS
    assert model_parameters("lat_linear") == LAT_DERIVATIVES + LAT_BIASES
