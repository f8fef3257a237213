"""Hostile scenario files are refused quickly, with a short, clear ScenarioError (see
tests/hostile_scenarios.py), and every YAML input of the project gets the same limits."""
import resource
import time

import pytest

from hostile_scenarios import CASES, write_case
from iesp_common.config import MAX_YAML_BYTES, excerpt, read_yaml
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_hostile_file_gets_a_short_clear_error(tmp_path, name):
    path, expected = write_case(tmp_path, name)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.monotonic()
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    msg = str(e.value)
    for part in expected:
        assert part in msg, msg[:2000]
    assert len(msg) < 1000, f"{len(msg)} characters: {msg[:300]}"
    assert time.monotonic() - t0 < 10.0
    grown_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0
    assert grown_kb < 100_000, f"peak memory grew by {grown_kb} kB"


def test_the_byte_offset_of_a_non_utf8_file_is_the_bad_byte(tmp_path):
    path, _ = write_case(tmp_path, "not_utf8")
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    offset = int(str(e.value).split("at offset ")[1].split()[0])
    assert path.read_bytes()[offset] == 0xE9


def test_the_yaml_limits_hold_for_every_config_file(tmp_path):
    """read_yaml is the reader of every config file (car, controllers, ABS, autopilot, campaigns)."""
    p = tmp_path / "car.yaml"
    p.write_text("a: &x [1]\n" + "".join(f"k{i}: *x\n" for i in range(101)))
    with pytest.raises(ValueError, match="car.yaml: refused: more than 100 aliases"):
        read_yaml(p)
    p.write_text("a: &x [1]\n" + "".join(f"k{i}: *x\n" for i in range(100)))
    assert read_yaml(p)["k99"] == [1]                      # 100 aliases are fine
    p.write_bytes(b"a: 1\n" + b"#" * MAX_YAML_BYTES)
    with pytest.raises(ValueError, match="larger than 1048576 bytes"):
        read_yaml(p)


def test_a_car_file_with_a_bad_field_is_named_through_the_scenario(tmp_path):
    car = tmp_path / "car.yaml"
    car.write_text("name: broken\nbody: {mass: -3}\n")
    data = {**_paper_dict(), "car": {"params_file": "car.yaml"}}
    with pytest.raises(ScenarioError) as e:
        parse_scenario(data, source="s.yaml", base_dir=tmp_path)
    msg = str(e.value)
    assert msg.startswith("s.yaml: field 'car.params_file' = 'car.yaml': not a valid car parameter file: "), msg
    assert f"{car}: field 'body." in msg, msg


def test_excerpt_cuts_long_values():
    assert excerpt("abc") == "'abc'"
    assert excerpt("x" * 100) == repr("x" * 60) + "... (100 characters)"
    assert len(excerpt(list(range(10**6)))) < 70
    assert excerpt(1e-300) == "1e-300"


def _paper_dict():
    import yaml
    from hostile_scenarios import PAPER
    return yaml.safe_load(PAPER)


def test_a_car_file_name_the_file_system_refuses_is_a_scenario_error(tmp_path):
    """Found by fuzzing (tests/unit/test_fuzz_loaders.py): a car.params_file with a part longer
    than the file system allows raised OSError (ENAMETOOLONG) out of the loader."""
    data = {**_paper_dict(), "car": {"params_file": "9" * 400 + ".yaml"}}
    with pytest.raises(ScenarioError) as e:
        parse_scenario(data, source="s.yaml", base_dir=tmp_path)
    assert str(e.value).startswith("s.yaml: field 'car.params_file' = '999"), str(e.value)
    assert "not a usable file name" in str(e.value) and len(str(e.value)) < 1000, str(e.value)


@pytest.mark.parametrize("value", ["2020-13-45", "2001-12-14t21:59:43.10-99:00", "9" * 5000, "!!int x",
                                   "!!bool maybe", "!!float ''", "!!timestamp x", "!!int 1e5"])
def test_a_value_yaml_cannot_make_is_a_scenario_error_with_its_line(tmp_path, value):
    """Found by fuzzing (tests/unit/test_fuzz_loaders.py): PyYAML's constructors let ValueError
    (an impossible date, an integer past Python's 4300-digit limit, !!int x), KeyError (!!bool maybe),
    IndexError (!!float '') and AttributeError (!!timestamp x) out of the loader."""
    from hostile_scenarios import PAPER
    path = tmp_path / "s.yaml"
    path.write_text(PAPER.replace("seed: 0\n", f"seed: {value}\n"))
    line = PAPER.split("seed: 0\n")[0].count("\n") + 1
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: not valid YAML: cannot make a value of "), msg
    assert f"line {line}," in msg and len(msg) < 1000, msg


@pytest.mark.parametrize("big", [10 ** 400, -(10 ** 400)])
def test_an_integer_beyond_the_floats_is_out_of_range(big):
    """Found by fuzzing (tests/unit/test_fuzz_loaders.py, its long profile, through a campaign's
    seeds): a range check (``limits.Range``, every bounded field of the scenario, campaign and node
    schemas) converted the value to float and raised OverflowError for an integer past 1.8e308."""
    with pytest.raises(ScenarioError) as e:
        parse_scenario({**_paper_dict(), "seed": big}, source="s.yaml")
    assert str(e.value).startswith("s.yaml: field 'seed' = ") and "must be in [0, 4294967295]" in str(e.value), \
        str(e.value)
