"""Waits shared by the campaign tests (unit: in-process; integration: through the graph)."""
import sqlite3
import time


def kill_after_first_result(p, out, sig, deadline_s):
    """Send ``sig`` to the campaign ``p`` as soon as its first result is in results.sqlite.
    Returns whether it was still running then. The runs left after the first are the margin: the
    test's own campaign has several of them, so that only a test process starved for seconds could
    see it end before the signal (and then the caller's assertion says so, not a count)."""
    deadline = time.monotonic() + deadline_s
    while time.monotonic() < deadline and p.poll() is None:
        if (out / "results.sqlite").exists():
            db = sqlite3.connect(out / "results.sqlite", timeout=30)
            try:
                n = db.execute("SELECT count(*) FROM results").fetchone()[0]
            except sqlite3.OperationalError:   # the schema not written yet
                n = 0
            finally:
                db.close()
            if n >= 1:
                p.send_signal(sig)
                return True
        time.sleep(0.02)
    return False
