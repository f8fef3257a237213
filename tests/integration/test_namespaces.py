"""Two complete cars in one DDS domain (issue 20): two graphs, each its own plant and ECUs, every
node under /car1 or /car2 (the nodes' topic names are relative), run at the same time on the same
ROS_DOMAIN_ID; each gives the summary of its scenario run alone (in-process, to the last bit), so
no message crossed from one car to the other."""
from __future__ import annotations

import math
import threading

import yaml

from iesp_common.launch import DomainLease
from iesp_scenario.scenario import load_scenario
from iesp_tools import run as run_mod
from iesp_tools.bag import open_bag
from iesp_tools.inprocess import run_scenario
from test_recording import short_scenario


def test_two_cars_under_two_namespaces_share_a_domain_without_cross_talk(tmp_path):
    a = short_scenario(tmp_path, 2.0, burst_time=1.0, name="car_a")           # IESP, rear-right burst at 1 s
    b = short_scenario(tmp_path, 2.0, burst_time=0.5, name="car_b")
    data = yaml.safe_load(b.read_text())
    data["controller"], data["burst"]["wheel"] = "none", "FL"                  # another car, another burst
    b.write_text(yaml.safe_dump(data, sort_keys=False))
    hold = DomainLease(namespace="/test")     # a domain only namespaced graphs may join while the test runs
    results = {}

    def car(ns, scen):
        results[ns] = run_mod.run(str(scen), tmp_path / ns.strip("/"), timeout=300, quiet=True,
                                  domain=hold.domain_id, namespace=ns)
    try:
        threads = [threading.Thread(target=car, args=args) for args in (("/car1", a), ("/car2", b))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=600)
    finally:
        hold.release()
    for ns, scen in (("/car1", a), ("/car2", b)):
        code, run_dir, rec = results[ns]
        assert code == 0, f"{ns}: exit {code}, logs in {run_dir / 'logs'}"
        log = (run_dir / "logs" / "plant.log").read_text()
        assert f"[{ns.strip('/')}.plant]" in log, log[:400]       # the node ran under its namespace
        ref = run_scenario(load_scenario(scen), record=False).summary.as_dict()
        for k, v in ref.items():
            got = rec["summary"][k]
            assert (got is None and math.isnan(v)) or got == v, f"{ns}: graph {k} = {got!r}, alone in-process {v!r}"
        # the bag keeps the graph's topic names: the tools read either car's bag alike
        assert open_bag(run_dir / "bag").counts["/vehicle/ground_truth"] == 401
    assert results["/car1"][2]["summary"] != results["/car2"][2]["summary"]
