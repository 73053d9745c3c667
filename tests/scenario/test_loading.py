import pytest

from undulate.scenario import ScenarioError, apply_overrides, load_scenario, read_yaml


def test_overrides_apply_before_validation(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("terrain:\n  kind: aubry_andre\n  perturbing_top_height_d: 0.1\n")
    s = load_scenario(
        path, ["terrain.perturbing_top_height_d=0.65", "trials.count=3", "gait.cycles=2"]
    )
    assert s.terrain.perturbing_top_height_d == 0.65
    assert s.trials.count == 3 and s.gait.cycles == 2


def test_override_into_a_list_item():
    data = apply_overrides(
        {"termination": [{"kind": "flip"}, {"kind": "exit"}]}, ["termination.0.height_m=0.2"]
    )
    assert data["termination"][0] == {"kind": "flip", "height_m": 0.2}


def test_override_typo_fails_like_a_yaml_typo(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("{}\n")
    with pytest.raises(ScenarioError, match=r"terrain\.perturbing_top_hight_d: Extra inputs"):
        load_scenario(path, ["terrain.kind=aubry_andre", "terrain.perturbing_top_hight_d=1"])


@pytest.mark.parametrize("text", ["novalue", "=3", "trials.count=[1"])
def test_malformed_override(text):
    with pytest.raises(ScenarioError, match="override"):
        apply_overrides({}, [text])


def test_override_index_out_of_range():
    with pytest.raises(ScenarioError, match="not an index"):
        apply_overrides({"termination": []}, ["termination.3.height_m=1"])


def test_malformed_yaml_names_file_and_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("trials:\n  count: 3\n terrain: [\n")
    with pytest.raises(ScenarioError) as caught:
        read_yaml(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:") and "malformed YAML" in message
    assert "\n" not in message


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="expected a mapping"):
        read_yaml(path)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        read_yaml(tmp_path / "nope.yaml")
