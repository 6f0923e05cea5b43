"""declare_parameters: read-only, described, constrained, with errors that name the parameter."""

from __future__ import annotations

import pytest

from robostar_core.params import Param, ParameterError, declare_parameters

pytest.importorskip("rclpy")

PARAMS = {
    "rate_hz": Param(100.0, "publish rate [Hz]", positive=True),
    "gain": Param(1.0, "multiplier", min=0.0, max=2.0),
    "mode": Param("arm_sdk", "command topic", choices=("arm_sdk", "lowcmd")),
    "name": Param("", "free text"),
}


@pytest.fixture
def make_node(ros_env):
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    rclpy.init()
    nodes = []

    def make(**overrides):
        node = Node(
            "params_test",
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
        )
        nodes.append(node)
        return node

    yield make
    for n in nodes:
        n.destroy_node()
    rclpy.try_shutdown()


def test_defaults_overrides_and_descriptors(make_node) -> None:
    from rclpy.parameter import Parameter

    node = make_node(gain=1.5, mode="lowcmd")
    values = declare_parameters(node, PARAMS)
    assert values == {"rate_hz": 100.0, "gain": 1.5, "mode": "lowcmd", "name": ""}
    [d] = node.describe_parameters(["gain"])
    assert d.read_only and d.description == "multiplier"
    assert d.additional_constraints == ">= 0.0; <= 2.0"
    result = node.set_parameters([Parameter("gain", value=0.5)])[0]
    assert not result.successful  # read-only: a runtime change is refused, not ignored
    assert node.get_parameter("gain").value == 1.5


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"rate_hz": 0.0}, r"rate_hz=0.0 must be > 0"),
        ({"gain": 3.0}, r"gain=3.0 must be >= 0.0; <= 2.0"),
        ({"mode": "walk"}, r"mode='walk' must be one of arm_sdk, lowcmd"),
        ({"rate_hz": "fast"}, r"parameter rate_hz:"),
    ],
)
def test_bad_values_name_the_parameter(make_node, overrides, match) -> None:
    with pytest.raises(ParameterError, match=match):
        declare_parameters(make_node(**overrides), PARAMS)
