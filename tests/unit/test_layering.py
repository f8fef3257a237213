"""Package layering: the plant can be installed and used without the ECUs, the driver, the
scenario package or the tools it is tested with; the cores import no tool. Checked on the source
(every import statement, also those inside functions) and on package.xml."""
import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
PROJECT = {p.name for p in SRC.iterdir() if (p / "package.xml").is_file()}
#: which project packages each package may import (and depend on in package.xml)
ALLOWED = {
    "iesp_msgs": set(),
    "iesp_common": {"iesp_msgs"},
    "iesp_vehicle_sim": {"iesp_common", "iesp_msgs"},
    "iesp_autopilot": {"iesp_common", "iesp_msgs"},
    "iesp_abs": {"iesp_common", "iesp_msgs"},
    "iesp_controller": {"iesp_common", "iesp_msgs"},
    "iesp_scenario": {"iesp_common", "iesp_msgs", "iesp_vehicle_sim", "iesp_autopilot"},
    "iesp_tools": {"iesp_common", "iesp_msgs", "iesp_vehicle_sim", "iesp_scenario", "iesp_autopilot",
                   "iesp_controller", "iesp_abs"},
}


def imported_packages(pkg: str) -> dict:
    """project package -> first 'file:line' importing it, over every module of ``pkg``."""
    found = {}
    for f in sorted((SRC / pkg).rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), filename=str(f))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else []
            for n in names:
                top = n.split(".")[0]
                if top in PROJECT and top != pkg:
                    found.setdefault(top, f"{f.relative_to(SRC)}:{node.lineno}")
    return found


def test_every_project_package_is_in_the_layering():
    assert PROJECT == set(ALLOWED), PROJECT ^ set(ALLOWED)


def test_no_package_imports_one_above_it():
    bad = {pkg: {p: where for p, where in imported_packages(pkg).items() if p not in ALLOWED[pkg]} for pkg in ALLOWED}
    bad = {k: v for k, v in bad.items() if v}
    assert not bad, f"imports across the layering: {bad}"


def test_package_xml_depends_on_no_package_above_it():
    for pkg, allowed in ALLOWED.items():
        deps = set(re.findall(r"<(?:exec_|build_)?depend>(\w+)</", (SRC / pkg / "package.xml").read_text()))
        assert not (deps & PROJECT) - allowed, (pkg, (deps & PROJECT) - allowed)


def test_the_check_sees_an_import_inside_a_function(tmp_path, monkeypatch):
    pkg = tmp_path / "iesp_vehicle_sim" / "iesp_vehicle_sim"
    pkg.mkdir(parents=True)
    (pkg / "x.py").write_text("def f():\n    from iesp_controller.iesp import Iesp\n    return Iesp\n")
    monkeypatch.setattr(__import__(__name__), "SRC", tmp_path)
    assert imported_packages("iesp_vehicle_sim") == {"iesp_controller": "iesp_vehicle_sim/iesp_vehicle_sim/x.py:2"}
