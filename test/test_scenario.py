import os
import re
import textwrap

import numpy as np
import pytest

from uav_manip_planner import scenario as sc_mod
from uav_manip_planner.scenario import ScenarioError, list_variants, load_scenario

EXPECTED = {
    ("square_on_surface", "1"), ("square_on_surface", "2"), ("square_on_surface", "2-on-surface"),
    ("square_on_surface", "3"), ("square_over_hill", "1"), ("square_over_bump", "1"),
    ("slide_square_on_rugged_surface", "1"), ("slide_square_on_rugged_surface", "1-on-surface"),
    ("square_with_single_drone", "1"), ("square_with_single_drone", "2"), ("square_with_single_drone", "3"),
    ("square_with_single_drone", "4"), ("square_with_single_drone", "5"),
}


def test_every_report_variant_is_there_and_loads():
    assert set(list_variants("report")) == EXPECTED
    assert EXPECTED <= set(list_variants())
    for name, variant in EXPECTED:
        sc = load_scenario(name, variant)
        assert sc.name == name and sc.variant == variant
        assert sc.description, "each variant documents its reconstruction"
        assert sc.obj.mass > 0 and all(d.cable_length > 0 for d in sc.drones)


def test_variant_options_follow_the_report():
    assert load_scenario("slide_square_on_rugged_surface", "1-on-surface").env_modes == (
        "fixed", "right-slide", "left-slide")
    assert load_scenario("square_over_bump", "1").require_contact
    assert load_scenario("square_on_surface", "2-on-surface").require_contact
    assert not load_scenario("square_on_surface", "2").require_contact
    assert len(load_scenario("square_with_single_drone", "1").drones) == 1
    frictions = sorted({s.friction for s in load_scenario("slide_square_on_rugged_surface", "1").environment})
    assert len(frictions) >= 2


GOOD = """
name: custom
environment:
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1, -1], [5, -1], [5, 0], [-1, 0]]}
object:
  mass: 1.0
  friction: 1.0
  polygons: [[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]]
drones:
  - {name: d0, mass: 0.5, max_thrust: 20, max_tilt: 0.7, cable_length: 1.0, attachment: [0.0, 0.5]}
bounds: {x: [-1, 5], y: [0, 3]}
variants:
  "1": {start: [0.5, 0.5, 0.0], goal: [2.0, 0.5, 0.0]}
"""

BAD = [
    ("missing field", "  mass: 1.0\n", "", "mass", "missing"),
    ("wrong type", "  mass: 1.0\n", "  mass: heavy\n", "mass", "'heavy'"),
    ("mass <= 0", "  mass: 1.0\n", "  mass: 0.0\n", "mass", "0.0"),
    ("cable <= 0", "cable_length: 1.0", "cable_length: -1.0", "cable_length", "-1.0"),
    ("negative friction", "friction: 0.5", "friction: -0.5", "friction", "-0.5"),
    ("non-convex", "[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]",
     "[[-0.5, -0.5], [0.5, -0.5], [0.0, 0.0], [0.5, 0.5], [-0.5, 0.5]]", "polygons[0]",
     "not convex (it turns back at vertex 2, [0.0, 0.0]"),
    ("non-convex, clockwise", "[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]",
     "[[-0.5, 0.5], [0.5, 0.5], [0.0, 0.0], [0.5, -0.5], [-0.5, -0.5]]", "polygons[0]",
     "not convex (it turns back at vertex 2, [0.0, 0.0]"),
    ("attachment outside", "attachment: [0.0, 0.5]", "attachment: [0.0, 0.9]", "attachment",
     "outside the object, 0.4 m from its nearest point [0.0, 0.5]"),
    ("normal outward", "attachment: [0.0, 0.5]}", "attachment: [0.0, 0.5], normal: [0.0, 1.0]}", "normal",
     "does not point into the object at its attachment [0.0, 0.5] (it must: the cable pulls away from it); "
     "did you mean [0.0, -1.0]?"),
    ("normal along the face", "attachment: [0.0, 0.5]}", "attachment: [-0.5, 0.2]}", "drones[0].normal",
     "[0.0, -1.0] (the default: none is given): does not point into the object at its attachment [-0.5, 0.2] "
     "(it must: the cable pulls away from it); the face it is on points in along [1.0, 0.0]"),
    ("unknown mode", '"1": {start', '"1": {env_modes: [hover], start', "env_modes", "'hover'"),
    ("non-convex shape", "[[-1, -1], [5, -1], [5, 0], [-1, 0]]", "[[-1, -1], [5, -1], [5, 0], [2, -0.5], [-1, 0]]",
     "shapes[0].vertices", "a non-convex environment shape is several convex shapes"),
    ("key given twice", "  mass: 1.0\n", "  mass: 1.0\n  mass: 2.0\n", "mass",
     "given twice in one mapping (first at line"),
    ("no variants", 'variants:\n  "1": {start: [0.5, 0.5, 0.0], goal: [2.0, 0.5, 0.0]}', "variants: {}",
     "variants", "the file has no variants"),
    ("cable within the radius", "cable_length: 1.0", "cable_length: 0.05", "drones[0]: cable_length 0.05 m",
     "not longer than the radius 0.1 m: the drone's body would overlap the object"),
    ("radius beyond the cable", "attachment: [0.0, 0.5]}", "attachment: [0.0, 0.5], radius: 3}",
     "drones[0]: cable_length 1 m not longer than the radius 3 m", "set cable_length or radius"),
    ("bodiless drone", "attachment: [0.0, 0.5]}", "attachment: [0.0, 0.5], radius: 0}", "drones[0].radius",
     "0: must be > 0"),
    ("no env mode", '"1": {start', '"1": {env_modes: [], start', "variants.1.env_modes", "[]: names no mode"),
    ("no gravity", "bounds: {x", "gravity: 0\nbounds: {x", "gravity", "0.0: must be > 0"),
    ("tilt past horizontal", "max_tilt: 0.7", "max_tilt: 2.0", "drones[0].max_tilt", "2: more than pi/2"),
    ("penetration through a shape", "bounds: {x", "max_penetration: 0.6\nbounds: {x", "max_penetration",
     "0.6: not below half the width of environment shape 'ground' (1 m wide)"),
    ("overlapping polygons", "[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]]",
     "[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], [[0.3, -0.5], [0.9, -0.5], [0.9, 0.0], [0.3, 0.0]]]",
     "object.polygons[1]", "overlaps polygons[0] by 0.2 m"),
    ("polygons apart", "[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]]",
     "[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], [[0.6, -0.5], [0.9, -0.5], [0.9, 0.0], [0.6, 0.0]]]",
     "object.polygons[1]", "touches none of polygons[0]"),
    ("goal out of bounds", "goal: [2.0, 0.5, 0.0]", "goal: [9.0, 0.5, 0.0]", "variants.1.goal",
     "outside the bounds (x in [-1.0, 5.0], y in [0.0, 3.0])"),
    ("goal turn in degrees", "goal: [2.0, 0.5, 0.0]", "goal: [2.0, 0.5, 90]", "variants.1.goal",
     "theta 90 is more than a full turn (2 pi = 6.2832 rad) either way: angles are in radians "
     "(90 degrees would be 1.5708)"),
    # beyond the values a world may have (scenario.MAX_LENGTH and the others): refused, not planned with overflows
    ("cable of 1e300 m", "cable_length: 1.0", "cable_length: 1e300", "drones[0].cable_length",
     "1e+300: must be at most 10000"),
    ("object far away", "[[-0.5, -0.5], [0.5, -0.5]", "[[-0.5, -0.5], [5e4, -0.5]", "object.polygons[0][1]",
     "[50000.0, -0.5]: a coordinate beyond 10000 m"),
    ("huge friction", "friction: 0.5", "friction: 1e300", "shapes[0].friction", "must be at most 100"),
    ("huge gravity", "bounds: {x", "gravity: 1e30\nbounds: {x", "gravity", "1e+30: must be at most 100"),
    ("huge goal radius", "bounds: {x", "goal_radius: 1e300\nbounds: {x", "goal_radius", "must be at most 1000"),
    ("a feather", "  mass: 1.0\n", "  mass: 1e-12\n", "object.mass",
     "1e-12: must be at least 0.01 kg (its weight at least 100 times the least force"),
    ("bounds far away", "bounds: {x: [-1, 5]", "bounds: {x: [-1, 1e9]", "bounds.x", "a bound beyond 10000 m"),
    ("two shapes of one name", "    - {name: ground,",
     "    - {name: ground, friction: 0.5, vertices: [[-1, -2], [5, -2], [5, -1], [-1, -1]]}\n    - {name: ground,",
     "shapes[1].name", "'ground': given to an environment shape before it"),
    ("a drone without a name", "{name: d0,", "{name: '',", "drones[0].name", "'': must not be empty"),
]


def write(tmp_path, text):
    p = tmp_path / "custom.yaml"
    p.write_text(textwrap.dedent(text))
    return str(p)


def test_inline_scenario_loads(tmp_path):
    sc = load_scenario(write(tmp_path, GOOD), "1")
    assert np.allclose(sc.obj.com, [0, 0]) and sc.drones[0].name == "d0"


@pytest.mark.parametrize("label,old,new,field,value", BAD, ids=[b[0] for b in BAD])
def test_malformed_file_names_file_field_and_value(tmp_path, label, old, new, field, value):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, "1")
    msg = str(e.value)
    assert path in msg and field in msg and value in msg, msg


def test_a_hook_on_a_seam_between_the_objects_polygons_is_refused(tmp_path):
    """A square made of two halves: a hook where they meet, its normal into the right half, would
    have its cable pull through the left half. The same hook on the outside (the top's middle,
    a corner of both halves) loads."""
    halves = ("polygons: [[[-0.5, -0.5], [0.0, -0.5], [0.0, 0.5], [-0.5, 0.5]], "
              "[[0.0, -0.5], [0.5, -0.5], [0.5, 0.5], [0.0, 0.5]]]")
    text = GOOD.replace("polygons: [[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]]", halves)
    assert load_scenario(write(tmp_path, text), "1").drones[0].attachment.tolist() == [0.0, 0.5]
    seam = text.replace("attachment: [0.0, 0.5]}", "attachment: [0.0, 0.0], normal: [1.0, 0.0]}")
    with pytest.raises(ScenarioError, match=re.escape(
            "drones[0].attachment: [0.0, 0.0]: its cable, pulling along [-1.0, 0.0] (away from the normal), "
            "runs into the object's polygons[0]")):
        load_scenario(write(tmp_path, seam), "1")


def test_numbers_with_an_exponent_are_numbers(tmp_path):
    """YAML 1.2's floats: 1e0, 5E-1 and 2e+1 are numbers (YAML 1.1 reads an exponent without a dot or
    its sign as a string); one too large to be finite is refused as such."""
    text = GOOD.replace("  mass: 1.0\n", "  mass: 1e0\n").replace("friction: 0.5", "friction: 5E-1")
    sc = load_scenario(write(tmp_path, text.replace("[5, -1], [5, 0]", "[5e0, -1], [5, 0]")), "1")
    assert sc.obj.mass == 1.0 and sc.environment[0].friction == 0.5 and sc.environment[0].vertices[:, 0].max() == 5.0
    with pytest.raises(ScenarioError, match=r"object\.mass: inf: must be finite"):
        load_scenario(write(tmp_path, GOOD.replace("  mass: 1.0\n", "  mass: 1e999\n")), "1")


def test_yes_no_on_off_are_words_not_booleans(tmp_path):
    """YAML 1.2's booleans: only true and false. A variant named off is "off" (YAML 1.1 read it as False),
    and a flag given as yes is refused as not true or false."""
    text = GOOD.replace('"1": {start', 'off: {start')
    sc = load_scenario(write(tmp_path, text), "off")
    assert sc.variant == "off" and sc.require_contact is False
    with pytest.raises(ScenarioError, match=r"variants\.off\.require_contact: 'yes': must be true or false"):
        load_scenario(write(tmp_path, text.replace("goal: [2.0, 0.5, 0.0]}", "goal: [2.0, 0.5, 0.0], require_contact: yes}")),
                      "off")


def test_unknown_names_list_the_known_ones():
    with pytest.raises(ScenarioError, match="known: .*square_on_surface"):
        load_scenario("no_such_scenario", "1")
    with pytest.raises(ScenarioError, match="known: 1, 2, 2-on-surface, 3"):
        load_scenario("square_on_surface", "9")


def test_installed_share_holds_every_scenario():
    import glob
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenarios")
    names = {os.path.basename(p)[:-5] for p in glob.glob(os.path.join(here, "*.yaml"))} - {"library"}
    assert names == {n for n, _ in EXPECTED}
    assert here in sc_mod.scenario_dirs()


def test_halfplanes_agree_with_point_in_polygon():
    rng = np.random.default_rng(0)
    poly = load_scenario("square_over_hill", "1").environment[1].vertices
    h = sc_mod.HalfPlanes(poly)
    for p in rng.uniform([2.0, -0.5], [4.5, 1.5], size=(500, 2)):
        for tol in (0.0, 0.1):
            assert h.contains(p[0], p[1], tol) == sc_mod.point_in_polygon(p, poly, tol)


def test_halfplanes_distance_is_euclidean_also_past_a_corner():
    """HalfPlanes.distance: 0 inside, the distance to the nearest edge outside (checked against a
    dense sampling of the boundary); past a corner it is the distance to the corner, where the
    tolerance of contains reaches further (the offset polygon's sharp corner); ShapeIndex.within
    uses it."""
    from uav_manip_planner.bodies import shape_index
    rng = np.random.default_rng(1)
    poly = load_scenario("square_over_hill", "1").environment[1].vertices
    h = sc_mod.HalfPlanes(poly)
    ts = np.linspace(0.0, 1.0, 2001)[:, None]
    boundary = np.vstack([a + ts * (b - a) for a, b in zip(poly, np.roll(poly, -1, axis=0))])
    for p in rng.uniform([2.0, -0.5], [4.5, 1.5], size=(300, 2)):
        want = 0.0 if sc_mod.point_in_polygon(p, poly) else float(np.min(np.hypot(*(boundary - p).T)))
        assert abs(h.distance(p[0], p[1]) - want) < 2e-3
    square = sc_mod.HalfPlanes(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]))
    assert square.contains(1.007, 1.007, 0.008) and square.distance(1.007, 1.007) == pytest.approx(0.007 * 2 ** 0.5)
    index = shape_index([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])])
    assert not index.within(1.007, 1.007, 0.008) and index.within(1.005, 1.005, 0.008)
    assert index.within(0.5, 1.006, 0.008) and not index.within(0.5, 1.009, 0.008)


def test_a_scenario_anywhere_uses_the_package_library_and_its_own(tmp_path):
    """A file outside scenarios/ names the package's environments, objects and drone models; a
    library.yaml beside it adds entries and overrides the package's by name."""
    body = textwrap.dedent("""
        name: elsewhere
        environment: plain_surface
        object: {OBJECT}
        drones:
          - {name: d0, model: standard, attachment: [0.0, 0.5]}
        bounds: {x: [-1, 5], y: [0, 3]}
        variants:
          "1": {start: [0.5, 0.5, 0.0], goal: [2.0, 0.5, 0.0]}
        """)
    path = tmp_path / "elsewhere.yaml"
    path.write_text(body.replace("{OBJECT}", "square"))
    sc = load_scenario(str(path), "1")
    package = load_scenario("square_on_surface", "1")
    assert sc.environment_name == "plain_surface"
    np.testing.assert_allclose(sc.environment[0].vertices, package.environment[0].vertices)
    assert sc.drones[0].max_thrust == package.drones[0].max_thrust
    # a library beside the file: a new object, and the package's drone model overridden
    (tmp_path / "library.yaml").write_text(textwrap.dedent("""
        objects:
          brick: {mass: 2.0, friction: 0.8, polygons: [[[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]]]}
        drone_models:
          standard: {mass: 0.7, max_thrust: 25.0, max_tilt: 0.6, cable_length: 1.2}
        """))
    path.write_text(body.replace("{OBJECT}", "brick").replace("[0.0, 0.5]", "[0.0, 0.2]"))
    sc = load_scenario(str(path), "1")
    assert sc.obj.mass == 2.0 and sc.drones[0].max_thrust == 25.0 and sc.drones[0].cable_length == 1.2
    assert sc.environment_name == "plain_surface"  # still the package's
    path.write_text(body.replace("{OBJECT}", "no_such_object"))
    with pytest.raises(ScenarioError, match=r"no_such_object.*known: .*brick.*square"):
        load_scenario(str(path), "1")
    path.write_text(body.replace("{OBJECT}", "square"))
    (tmp_path / "library.yaml").write_text("drone_models:\n  standard: {mass: 0.7, max_thrust: 25.0, max_tilt: -0.6, "
                                           "cable_length: 1.2}\n")
    with pytest.raises(ScenarioError, match=rf"^{tmp_path / 'library.yaml'}: drone_models\.standard\.max_tilt: -0\.6: "
                                            r"must be > 0"):  # named where it is written, not in the drone's entry
        load_scenario(str(path), "1")


@pytest.mark.parametrize("where,old,new", [
    ("variants.1.require_contacts", '"1": {start:', '"1": {require_contacts: true, start:'),
    ("drones[0].cable_lenght", "cable_length: 1.0,", "cable_lenght: 1.0, cable_length: 1.0,"),
    ("object.frction", "  friction: 1.0\n", "  friction: 1.0\n  frction: 1.0\n"),
    ("bounds.z", "bounds: {x: [-1, 5], y: [0, 3]}", "bounds: {x: [-1, 5], y: [0, 3], z: [0, 1]}"),
])
def test_a_misspelt_field_is_refused_not_ignored(tmp_path, where, old, new):
    assert old in GOOD
    path = tmp_path / "custom.yaml"
    path.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ScenarioError, match=rf"{where.replace('[', '.').replace(']', '.')}: unknown field \(known: "):
        load_scenario(str(path), "1")


def test_a_file_read_again_is_its_current_text_and_the_callers_own(tmp_path):
    """The parse and the build of an unchanged file are kept (scenario._parsed, load_scenario): a
    rewritten file, even of the same size at once, gives its new values, and changing one load's
    data or scenario changes no later load."""
    from uav_manip_planner import scenario as scenario_module
    path = write(tmp_path, GOOD)
    first = scenario_module._read_yaml(path)
    first["object"]["mass"] = 99.0  # the caller's own copy
    built = load_scenario(path, "1")
    assert built.obj.mass == pytest.approx(1.0)
    built.obj.mass, built.environment[0].vertices[0, 0] = 99.0, 42.0  # so is a built scenario
    again = load_scenario(path, "1")
    assert again.obj.mass == pytest.approx(1.0) and again.environment[0].vertices[0, 0] != 42.0
    assert "mass: 1.0" in GOOD
    with open(path, "w") as f:  # same length, same moment
        f.write(textwrap.dedent(GOOD).replace("mass: 1.0", "mass: 2.0", 1))
    assert load_scenario(path, "1").obj.mass == pytest.approx(2.0)


def test_a_variants_options_override_the_planner_and_bad_ones_name_the_field(tmp_path):
    """A variant's ``options`` are planner option overrides for that variant (api.options_for): a
    coarser step makes fewer waypoints of the same motion; an unknown option or a value
    of the wrong kind is refused naming the file, the variant's field, the option and the value."""
    from uav_manip_planner import api
    text = GOOD.replace('''  "1": {start: [0.5, 0.5, 0.0], goal: [2.0, 0.5, 0.0]}''', '''\
  plain: {start: [0.5, 0.5, 0.0], goal: [4.0, 0.5, 0.0]}
  coarse: {start: [0.5, 0.5, 0.0], goal: [4.0, 0.5, 0.0],
           options: {step: 0.3, translation_step: 0.6}}
  bad: {start: [0.5, 0.5, 0.0], goal: [4.0, 0.5, 0.0], options: {stepp: 0.1}}
  wrong: {start: [0.5, 0.5, 0.0], goal: [4.0, 0.5, 0.0], options: {step: big}}''')
    path = write(tmp_path, text)
    plain, coarse = (api.plan(path, v, seed=0).document for v in ("plain", "coarse"))
    assert plain["success"] and coarse["success"]
    assert len(coarse["waypoints"]) < len(plain["waypoints"])
    with pytest.raises(ScenarioError, match=r"custom.yaml: variants\.bad\.options: planner option stepp: unknown"):
        api.plan(path, "bad", seed=0)
    with pytest.raises(ScenarioError, match=r"variants\.wrong\.options: planner option step: 'big': must be a number"):
        api.plan(path, "wrong", seed=0)
    for option, value, why in (("step", -1, "must be > 0"), ("step", 0, "must be > 0"),
                               ("max_nodes", -5, "must be at least 1"), ("goal_bias", 1.5, r"must be within \[0, 1\]"),
                               ("merge_radius", -0.1, "must be >= 0")):
        with pytest.raises(ValueError, match=rf"planner option {option}: {value}: {why}"):
            api.planner_options("default", **{option: value})


def test_the_api_refuses_a_bad_seed_or_time_limit_naming_it():
    from uav_manip_planner import api, cli
    assert cli.MAX_SEED == api.MAX_SEED
    for kw, field in (({"seed": -1}, "seed"), ({"seed": 2 ** 32}, "seed"), ({"seed": 1.5}, "seed"),
                      ({"time_limit": -1}, "time_limit"), ({"time_limit": 0}, "time_limit"),
                      ({"time_limit": "10"}, "time_limit"), ({"time_limit": float("nan")}, "time_limit")):
        with pytest.raises(ValueError, match=rf"^{field}: .*: must be"):
            api.plan("square_on_surface", "1", **kw)


def test_a_path_that_is_no_file_is_named_for_what_it_is(tmp_path):
    """A folder given as the scenario, or as the library beside one, is refused as what it is, not
    reported missing (nor, for the library, silently left out)."""
    with pytest.raises(ScenarioError, match=r"a directory \(a scenario is a YAML file"):
        load_scenario(str(tmp_path), "1")
    path = write(tmp_path, GOOD)
    (tmp_path / "library.yaml").mkdir()
    with pytest.raises(ScenarioError, match=r"library\.yaml: not a regular file"):
        load_scenario(path, "1")
