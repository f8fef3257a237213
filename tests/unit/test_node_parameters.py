"""iesp_common.ros.declare_parameters, the nodes' one way of declaring and checking their ROS
parameters: each parameter's descriptor (description with the unit, range, read-only) and the
error of a bad value (wrong type, NaN, out of range, a rule of the model), in process: an rclpy
context of the test's own on a leased domain (no other process)."""
import math
from typing import Literal

import pytest
import rclpy
from pydantic import Field
from rcl_interfaces.msg import ParameterType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from iesp_common import limits
from iesp_common.launch import DomainLease
from iesp_common.ros import EcuParameters, declare_parameters
from iesp_common.schema import StrictModel, integer, number, problem


class Example(StrictModel):
    period: number(limits.CONTROL_PERIOD, "lockstep period") = 0.005
    gain: number(limits.Range(0.0, math.inf, lo_open=True), "a gain", "1/s") = 2.0
    seed: integer(limits.SEED, "a seed") = 0
    mode: Literal["lockstep", "realtime"] = Field("lockstep", description="how it runs")
    topics: list[str] = Field(["/a=1"], description="topics")
    noise_std: number(limits.Range(0.0, 1.0), "noise") = Field(0.0, alias="noise.std")

    def model_post_init(self, _context):
        if self.gain > 100.0 and self.mode == "realtime":
            raise problem("must be <= 100 in realtime mode", self.gain, "gain")


@pytest.fixture
def make_node():
    with DomainLease() as lease:
        context = Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        nodes = []

        def make(**overrides):
            node = Node(f"params_test_{len(nodes)}", context=context,
                        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
            nodes.append(node)
            return node
        try:
            yield make
        finally:
            for n in nodes:
                n.destroy_node()
            rclpy.shutdown(context=context)


def test_defaults_and_descriptors(make_node):
    node = make_node()
    p = declare_parameters(node, Example)
    assert (p.period, p.gain, p.seed, p.mode, p.topics, p.noise_std) == (0.005, 2.0, 0, "lockstep", ["/a=1"], 0.0)
    d = node.describe_parameter("period")
    assert d.description == "lockstep period [s]" and d.read_only and d.type == ParameterType.PARAMETER_DOUBLE
    fr = d.floating_point_range[0]
    assert (fr.from_value, fr.to_value, fr.step) == (1e-4, 0.1, 0.0) and d.additional_constraints == "must be in [0.0001, 0.1] s"
    g = node.describe_parameter("gain")
    assert g.description == "a gain [1/s]" and not g.floating_point_range and g.additional_constraints == "must be > 0"
    s = node.describe_parameter("seed")
    assert s.type == ParameterType.PARAMETER_INTEGER
    assert (s.integer_range[0].from_value, s.integer_range[0].to_value, s.integer_range[0].step) == (0, 2**32 - 1, 0)
    assert node.describe_parameter("mode").additional_constraints == "one of lockstep, realtime"
    assert node.describe_parameter("topics").type == ParameterType.PARAMETER_STRING_ARRAY
    assert node.describe_parameter("noise.std").floating_point_range[0].to_value == 1.0
    # read-only: set at start (overrides), never later
    assert not node.set_parameters([Parameter("gain", value=3.0)])[0].successful


def test_overrides_are_read_and_a_run_time_default_applies(make_node):
    node = make_node(period=0.01, mode="realtime", topics=["/b=2"], **{"noise.std": 0.5})
    p = declare_parameters(node, Example, {"seed": 7})
    assert (p.period, p.mode, p.topics, p.noise_std, p.seed) == (0.01, "realtime", ["/b=2"], 0.5, 7)


@pytest.mark.parametrize("overrides,expected", [
    ({"period": math.nan}, "parameter 'period' = nan: must be finite"),
    ({"period": 0.5}, "parameter 'period' = 0.5: must be in [0.0001, 0.1] s"),
    ({"period": 1}, "parameter 'period' = 1: must be a double (write 1.0)"),
    ({"period": "fast"}, "parameter 'period' = 'fast': must be a double"),
    ({"gain": 0.0}, "parameter 'gain' = 0.0: must be > 0"),
    ({"gain": math.inf}, "parameter 'gain' = inf: must be finite"),
    ({"seed": -1}, "parameter 'seed' = -1: must be in [0, 4294967295]"),
    ({"seed": 1.5}, "parameter 'seed' = 1.5: must be an integer"),
    ({"mode": "fast"}, "parameter 'mode' = 'fast': must be one of lockstep, realtime"),
    ({"topics": "/a=1"}, "parameter 'topics' = '/a=1': must be a list of strings"),
    ({"noise.std": 2.0}, "parameter 'noise.std' = 2.0: must be in [0, 1]"),
    ({"gain": 200.0, "mode": "realtime"}, "parameter 'gain' = 200.0: must be <= 100 in realtime mode"),
])
def test_a_bad_value_is_refused_naming_the_parameter_and_the_value(make_node, overrides, expected):
    with pytest.raises(ValueError) as e:
        declare_parameters(make_node(**overrides), Example)
    assert str(e.value) == expected


def test_every_problem_is_listed(make_node):
    with pytest.raises(ValueError) as e:
        declare_parameters(make_node(period=0.5, **{"noise.std": -1.0}), Example)
    assert str(e.value).splitlines() == ["parameter 'period' = 0.5: must be in [0.0001, 0.1] s",
                                         "parameter 'noise.std' = -1.0: must be in [0, 1]"]


def test_the_ecu_parameters(make_node):
    node = make_node(control_period=0.01)
    p = declare_parameters(node, EcuParameters, {"expected_subscribers": ["/out=1"]})
    assert p.control_period == 0.01 and p.expected_subscribers == ["/out=1"]
    assert node.get_parameter("expected_subscribers").value == ["/out=1"]
    assert node.describe_parameter("control_period").floating_point_range[0].from_value == limits.CONTROL_PERIOD.lo
