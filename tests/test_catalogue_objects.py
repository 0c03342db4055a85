"""The catalogue's objects are made as real ones are: one connected surface, handles met at both ends."""

import numpy as np
import pytest

from gbc_framework.superquadric import inside_outside, superquadric_mesh, to_canonical
from gbc_plugins.selectors.catalogue import CATALOGUE, TEMPLATES
from gbc_plugins.selectors.catalogue_objects import place_parts, placed_mesh, reach_into


@pytest.mark.parametrize("index", range(len(CATALOGUE)), ids=[t.name for t in CATALOGUE])
def test_every_catalogue_object_is_one_connected_surface(index):
    """As the training draws them (seed 0, variants 0–2, its mesh resolution): a teapot's handle
    beside its round body or scissors' blades apart from their loops would teach the selector
    attachments no real object has."""
    for variant in range(3):
        placed = place_parts(CATALOGUE[index], np.random.default_rng([0, index, variant]))
        mesh = placed_mesh(placed, 40, 64)
        assert len(mesh.split(only_watertight=False)) == 1, (CATALOGUE[index].name, variant)


@pytest.mark.parametrize("name", ["mug", "cup", "jug", "teapot", "kettle", "watering_can"])
def test_side_handles_meet_their_body_at_both_ends(name):
    """A loop handle: both halves of the bent part enter the body (a cup's tapered wall left the
    lower end of its handle in the air)."""
    for seed in range(5):
        placed = place_parts(TEMPLATES[name], np.random.default_rng(seed))
        body = placed[0].params
        for p in placed[1:]:
            if not (p.part.kind.startswith("bent") and p.part.attach in ("side", "opposite")):
                continue
            vertices = superquadric_mesh(p.params, 60, 96).vertices
            upper = to_canonical(vertices, p.params)[:, 2] > 0
            inside = inside_outside(to_canonical(vertices, body), body) < 1.0
            assert inside[upper].any() and inside[~upper].any(), (name, seed, p.part.name)


def test_reach_into_moves_a_floating_part_the_least_step_and_leaves_an_attached_one():
    placed = place_parts(TEMPLATES["teapot"], np.random.default_rng(0))
    body, handle = placed[0].params, placed[1].params
    assert reach_into(body, handle, np.array([-1.0, 0.0, 0.0])) is handle  # placed: it enters already
    away = handle.copy()
    away[9] += 0.03  # 3 cm out: it floats
    moved = reach_into(body, away, np.array([-1.0, 0.0, 0.0]))
    step = 2.0 * away[2] / 40
    assert away[9] - moved[9] > 0.03 - step and np.array_equal(moved[10:], away[10:])
    back = moved.copy()
    back[9] += step  # one step less does not reach
    assert reach_into(body, back, np.array([-1.0, 0.0, 0.0]))[9] == pytest.approx(moved[9])
    far = handle.copy()
    far[9] += 0.5
    with pytest.raises(ValueError, match="cannot reach"):  # farther than its own length: no step reaches
        reach_into(body, far, np.array([-1.0, 0.0, 0.0]))
