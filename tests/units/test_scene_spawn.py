"""How many robots a spawn disc takes (``scene.spawn_capacity``), through ``parse_scene``.

The rule (``SPAWN_PACKING``): random placement fills 0.4 of the area, counted in discs of
the separation's diameter (0.25 m) over a disc grown by half a separation. A radius of 1 m
gives 0.4 x ((1 + 0.125) / 0.125) ** 2 = 32.4, so 32 robots; 3 m gives 0.4 x 25 ** 2 = 250.
"""

import pytest

from ehgrn.errors import InputError
from ehgrn.scene import parse_scene, spawn_capacity

SCENE = """
name = "spawn"
duration = 2.0
[swarm]
count = {count}
spawn = {{ center = [0.0, -6.0], radius = {radius} }}
[[targets]]
position = [0.0, 0.0]
"""


@pytest.mark.parametrize(("radius", "capacity"), [(1.0, 32), (3.0, 250)])
def test_a_disc_takes_its_capacity_and_refuses_one_more(radius, capacity):
    assert parse_scene(SCENE.format(count=capacity, radius=radius)).robot_count == capacity
    with pytest.raises(InputError) as caught:
        parse_scene(SCENE.format(count=capacity + 1, radius=radius), "s.toml")
    assert str(caught.value) == (
        f"s.toml: swarm.spawn.radius: a disc of {radius:g} m holds at most {capacity} robots "
        f"0.25 m apart, not {capacity + 1}"
    )


def test_the_capacity_follows_the_separation():
    # 0.5 m apart in a 1 m disc: 0.4 x (1.25 / 0.25) ** 2 = 10
    assert spawn_capacity(1.0, 0.5) == 10
