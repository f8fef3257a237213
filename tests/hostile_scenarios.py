"""Hostile scenario files (found by fuzzing mutated scenario files), shared by the unit tests and the
run_scenario.sh tests: each must be refused with a clear ScenarioError that names the file and,
where the problem is a field's, the field and its value, and no traceback.

``CASES[name] = (content, expected)``: the file's content (text or bytes) and the substrings its
error message must hold (``{file}`` stands for the file's path)."""
from pathlib import Path

PAPER = (Path(__file__).resolve().parents[1] / "scenarios" / "paper_bend100_rr_burst_iesp.yaml").read_text()


def _paper(old: str, new: str) -> str:
    assert old in PAPER, old
    return PAPER.replace(old, new)


def laughs(levels: int, width: int = 10) -> str:
    """The pedal schedule as a 'billion laughs': level i is a list of ``width`` aliases of level
    i - 1, so level ``levels - 1`` expands to width**levels items (about 1.8 KB of YAML for 9)."""
    rows = ["    - &a0 [" + ", ".join(["lol"] * width) + "]"]
    rows += [f"    - &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return _paper("pedals:\n  speed_holder: {speed: 26.3889, until: 6.0, after: hold}\n",
                  "pedals:\n  schedule:\n" + "\n".join(rows) + "\n")


CASES = {
    # 1.8 KB of aliases expanding to 10**9 items (the old validator built a 580 MB error line)
    "billion_laughs": (laughs(9), ["{file}: refused: its aliases expand to", "nodes (at most 100000)"]),
    # 1.9 KB, one level more (the old validator ended in a MemoryError)
    "billion_laughs_deeper": (laughs(10), ["{file}: refused: its aliases expand to"]),
    "too_many_aliases": (PAPER + "".join(f"x{i}: *r\n" for i in range(102)).replace("x0: *r", "x0: &r 1"),
                         ["{file}: refused: more than 100 aliases"]),
    "recursive_alias": (_paper("controller: iesp\n", "controller: &c [*c]\n"),
                        ["{file}: refused: an alias refers to the node that contains it"]),
    # a 5 MB value: the file is refused whole, its content never echoed
    "five_megabyte_value": (_paper("description: 100 m", "description: " + "x" * 5_000_000 + " 100 m"),
                            ["{file}: larger than 1048576 bytes (1 MiB)"]),
    # a long value below the size limit: quoted as a 60-character excerpt with its length
    "long_value_excerpt": (_paper("controller: iesp", "controller: " + "e" * 900_000),
                           ["{file}: field 'controller' = '" + "e" * 60 + "'... (900000 characters): must be"]),
    "not_utf8": (_paper("100 m right bend", "100 m right bend caf\xe9").encode("latin-1"),
                 ["{file}: not UTF-8 text: byte 0xe9 at offset "]),
    "control_period_tiny": (_paper("control_period: 0.005", "control_period: 1.0e-300"),
                            ["{file}: field 'control_period' = 1e-300: must be in [0.0001, 0.1] s"]),
    "burst_mu_tiny": (_paper("mu_long_burst: 0.05", "mu_long_burst: 1.0e-300"),
                      ["{file}: field 'burst.mu_long_burst' = 1e-300: must be in [0.01, 1.5]"]),
    "seed_float": (_paper("seed: 0", "seed: 1.0e+40"), ["{file}: field 'seed' = 1e+40: must be an integer"]),
    "seed_too_large": (_paper("seed: 0", "seed: 4294967296"),
                       ["{file}: field 'seed' = 4294967296: must be in [0, 4294967295]"]),
    # YAML 1.1 (PyYAML) reads a float without a '.' (1e-9) as a string: say so
    "exponent_without_dot": (_paper("integration_step: 0.001", "integration_step: 1e-3"),
                             ["{file}: field 'integration_step' = '1e-3': must be a number (YAML reads 1e-3 as "
                              "text: write 1.0e-3)"]),
    "integration_step_tiny": (_paper("integration_step: 0.001", "integration_step: 1.0e-9"),
                              ["{file}: field 'integration_step' = 1e-09: must be in [1e-05, 0.01] s"]),
    "car_file_not_a_car": (_paper("params_file: saloon.yaml", "params_file: /etc/passwd"),
                           ["{file}: field 'car.params_file' = '/etc/passwd': not a valid car parameter file: "
                            "/etc/passwd: the top level must be a mapping"]),
    "unsafe_name": (_paper("name: paper_bend100_rr_burst_iesp", "name: ../../ESCAPED"),
                    ["{file}: field 'name' = '../../ESCAPED': must be a safe file name"]),
}


def write_case(directory: Path, name: str) -> tuple[Path, list[str]]:
    """Write CASES[name] to ``directory/<name>.yaml``; (its path, the expected message parts)."""
    content, expected = CASES[name]
    path = directory / f"{name}.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path, [e.replace("{file}", str(path)) for e in expected]
