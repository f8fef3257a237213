"""The suite's own rules, checked on its source: no call that can wait for ever.

Every test has pytest-timeout's limit (pytest.ini); on top of that, each call in a test that
waits for another process must carry its own timeout, so a hung child fails the test that started
it, with its output, instead of using up the whole limit or the CI budget.
"""
import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
#: subprocess functions that wait for the child
WAITING = {"run", "call", "check_call", "check_output"}


def _unbounded_waits(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        f = node.func
        kw = {k.arg for k in node.keywords}
        if "timeout" in kw:
            continue
        if isinstance(f.value, ast.Name) and f.value.id == "subprocess" and f.attr in WAITING:
            yield node.lineno, f"subprocess.{f.attr}(...)"
        elif f.attr in ("wait", "communicate", "join") and not node.args:
            yield node.lineno, f"{ast.unparse(f)}()"


def test_every_wait_for_another_process_in_the_tests_has_a_timeout():
    files = sorted(TESTS.rglob("test_*.py")) + sorted(TESTS.rglob("conftest.py"))
    assert len(files) > 30
    found = [f"{p.relative_to(TESTS)}:{line}: {what}" for p in files for line, what in _unbounded_waits(p)]
    assert not found, "calls without a timeout:\n" + "\n".join(found)


def test_the_check_finds_an_unbounded_wait(tmp_path):
    bad = tmp_path / "test_bad.py"
    bad.write_text("import subprocess\nsubprocess.run(['true'])\np = subprocess.Popen(['true'])\np.wait()\n"
                   "subprocess.run(['true'], timeout=5)\np.wait(timeout=5)\n")
    assert [line for line, _ in _unbounded_waits(bad)] == [2, 4]
