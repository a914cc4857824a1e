"""Robot models as users have them: meshes, package URIs, extra joints, inertias, bad numbers.

The catalogue arms (tests/data/arms, docs/arms.md) are public descriptions laid here
unmodified; the small synthetic models below each carry one of the problems found in the wild.
"""

from __future__ import annotations

import logging
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from pingpong.exceptions import ModelError
from pingpong.robot import (
    RobotSpec,
    add_arm_and_table,
    describe_robot,
    drake_mesh,
    resolve_model,
)
from pingpong.scenario import load_scenario

ARMS = Path(__file__).parent / "data" / "arms"
CATALOGUE = ARMS / "arms.yaml"
NAMES = ("kuka_iiwa", "franka_panda", "xarm7", "kinova_gen3")


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh cache folder for the module (converted meshes and prepared models go there)."""
    cache = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PINGPONG_CACHE_DIR", str(cache))
        yield cache


def _build(spec: RobotSpec):
    scene = add_arm_and_table(DiagramBuilder(), time_step=0.0, robot=spec)
    return scene


@pytest.mark.parametrize("name", NAMES)
def test_catalogue_arm_loads_unmodified(name: str, _cache: Path) -> None:
    """Each catalogue arm loads from its files as published: seven revolute arm joints that
    carry the paddle, nothing else moving, positive effort limits from the model, and its
    STL meshes (8 each but the Panda's OBJ ones) converted into the cache."""
    spec = load_scenario(name, CATALOGUE, describe=False).robot
    scene = _build(spec)
    plant = scene.plant
    joints = scene.robot.arm_joints
    assert len(joints) == 7 and plant.num_positions() == 7
    assert all(scene.robot.effort[j.name()] > 0.0 for j in joints)
    prepared = resolve_model(Parser(MultibodyPlant(0.0)), spec)
    meshes = re.findall(r'(?:filename|file)="([^"]+)"', prepared.read_text())
    assert meshes and all(Path(m).suffix == ".obj" and Path(m).is_file() for m in meshes)
    converted = {m for m in meshes if Path(m).parent == _cache / "meshes"}
    assert len(converted) == {"kuka_iiwa": 8, "franka_panda": 0, "xarm7": 8, "kinova_gen3": 8}[name]


def test_non_arm_joints_are_locked_and_logged(caplog: pytest.LogCaptureFixture) -> None:
    """The Panda's two prismatic fingers (one a mimic joint) are welded at their defaults and
    the log names them; its package://meshes URIs (no package.xml) resolve in its folder."""
    spec = load_scenario("franka_panda", CATALOGUE, describe=False).robot
    with caplog.at_level(logging.INFO, logger="pingpong"):
        scene = _build(spec)
    assert [j.name() for j in scene.robot.arm_joints] == [f"panda_joint{i}" for i in range(1, 8)]
    text = caplog.text
    assert "panda_finger_joint1=0" in text and "panda_finger_joint2=0" in text
    assert "package://meshes/" in text and "franka_panda" in text


def test_unknown_package_names_robot_packages(tmp_path: Path) -> None:
    """A package:// URI that neither robot.packages nor the folders above the model provide is
    refused naming robot.packages; naming the folder in robot.packages resolves it."""
    src = ARMS / "xarm7" / "example-robot-data"
    model = tmp_path / "x" / "xarm7.urdf"
    model.parent.mkdir()
    shutil.copy(src / "robots/xarm_description/urdf/xarm7.urdf", model)
    spec = RobotSpec(model=str(model), base_frame="link_base", paddle_frame="link7")
    with pytest.raises(ModelError, match=r"robot.packages: \{example-robot-data: FOLDER\}"):
        _build(spec)
    spec.packages = {"example-robot-data": str(src)}
    assert len(_build(spec).robot.arm_joints) == 7


def test_mesh_cache_is_keyed_on_content(tmp_path: Path, _cache: Path) -> None:
    """The same STL under two names converts once (one OBJ); another content gives another."""
    stl = ARMS / "kuka_iiwa" / "meshes" / "link_1.stl"
    copy = tmp_path / "copy.stl"
    shutil.copy(stl, copy)
    a, b = drake_mesh(stl, _cache), drake_mesh(copy, _cache)
    assert a == b and a.suffix == ".obj"
    other = drake_mesh(ARMS / "kuka_iiwa" / "meshes" / "link_2.stl", _cache)
    assert other != a


def test_dae_unit_is_applied(tmp_path: Path, _cache: Path) -> None:
    """A COLLADA mesh in millimetres (unit meter="0.001") converts to metres."""
    import trimesh

    box = trimesh.creation.box(extents=(100.0, 100.0, 100.0))  # 100 mm
    dae = tmp_path / "box.dae"
    dae.write_bytes(trimesh.exchange.dae.export_collada(box))
    text = dae.read_text()
    text = text.replace("<asset>", '<asset><unit meter="0.001" name="millimeter"/>', 1)
    dae.write_text(text)
    out = trimesh.load(drake_mesh(dae, _cache), force="mesh")
    assert np.allclose(out.extents, 0.1, atol=1e-6)


def _chain_urdf(n: int, inertia: str = 'ixx="0.01" iyy="0.01" izz="0.01"') -> str:
    links = "".join(f'<link name="l{i}"><inertial><mass value="1"/><inertia {inertia} ixy="0" '
                    f'ixz="0" iyz="0"/></inertial></link>' for i in range(n + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child '
                     f'link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="{i % 2} {1 - i % 2} 0"/>'
                     f'<limit lower="-2" upper="2" effort="50" velocity="3"/></joint>'
                     for i in range(1, n + 1))
    return f'<robot name="chain">{links}{joints}</robot>'


def test_eight_joints_ask_for_arm_joints(tmp_path: Path, caplog: pytest.LogCaptureFixture
                                         ) -> None:
    """Eight revolute joints from base to tip are ambiguous (robot.arm_joints is asked for);
    with the seven named, the eighth is locked and logged."""
    model = tmp_path / "chain.urdf"
    model.write_text(_chain_urdf(8))
    spec = RobotSpec(model=str(model), base_frame="l0", paddle_frame="l8")
    with pytest.raises(ModelError, match="robot.arm_joints: .* 8 revolute joints"):
        _build(spec)
    spec.arm_joints = [f"j{i}" for i in range(1, 8)]
    with caplog.at_level(logging.INFO, logger="pingpong"):
        assert [j.name() for j in _build(spec).robot.arm_joints] == spec.arm_joints
    assert "j8=0" in caplog.text


def test_non_physical_inertia_names_the_link_or_is_fixed(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """Principal moments that break the triangle inequality are refused naming the link and
    robot.fix_inertia; with robot.fix_inertia: true the model loads and the fix is logged."""
    model = tmp_path / "bad.urdf"
    model.write_text(_chain_urdf(7, 'ixx="0.001" iyy="0.001" izz="0.01"'))
    spec = RobotSpec(model=str(model), base_frame="l0", paddle_frame="l7")
    with pytest.raises(ModelError, match="link 'l0' has a non-physical inertia.*fix_inertia"):
        _build(spec)
    spec.fix_inertia = True
    with caplog.at_level(logging.WARNING, logger="pingpong"):
        assert len(_build(spec).robot.arm_joints) == 7
    assert "robot.fix_inertia: link 'l0'" in caplog.text


def test_massless_moving_mujoco_link_is_named(tmp_path: Path) -> None:
    """A MuJoCo body moved by a joint with zero mass is refused naming the link and joint
    (a massless body without a joint, like the Kinova's base, is accepted: catalogue test)."""
    model = tmp_path / "arm.xml"
    model.write_text('<mujoco><worldbody><body name="b0"><body name="b1"><inertial pos="0 0 0" '
                     'mass="0" diaginertia="0 0 0"/><joint name="j1" axis="0 0 1"/>'
                     '<geom size="0.1"/></body></body></worldbody></mujoco>')
    with pytest.raises(ModelError, match="link 'b1', moved by joint 'j1', has zero mass"):
        _build(RobotSpec(model=str(model), base_frame="b0", paddle_frame="b1"))


@pytest.mark.parametrize("field,value", [("X_WB", [math.nan, -1.9, 0.0]),
                                         ("X_FH", [0.0, math.inf, 0.0])])
def test_nan_in_robot_section_is_refused_naming_the_field(field: str, value: list) -> None:
    """A NaN or inf translation in robot: is a ModelError naming the field, not a crash."""
    spec = RobotSpec()
    getattr(spec, field).translation = value
    with pytest.raises(ModelError, match=rf"robot.{field}.translation: must be finite"):
        describe_robot(spec)


def test_sdformat_model_with_stl_mesh_loads(tmp_path: Path, _cache: Path) -> None:
    """An SDFormat arm whose link names an STL mesh by a relative URI loads: the mesh is
    converted, the seven joints found from base to tip."""
    shutil.copy(ARMS / "kuka_iiwa" / "meshes" / "link_1.stl", tmp_path / "link.stl")
    links = "".join(f'<link name="l{i}"><pose>0 0 {0.1 * i} 0 0 0</pose><inertial><mass>1'
                    f'</mass><inertia><ixx>0.01</ixx><iyy>0.01</iyy><izz>0.01</izz></inertia>'
                    f'</inertial><collision name="c"><geometry><mesh><uri>link.stl</uri>'
                    f'</mesh></geometry></collision></link>' for i in range(8))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent>l{i - 1}</parent><child>l{i}'
                     f'</child><axis><xyz>{i % 2} {1 - i % 2} 0</xyz><limit><lower>-2</lower>'
                     f'<upper>2</upper><effort>40</effort><velocity>3</velocity></limit>'
                     f'</axis></joint>' for i in range(1, 8))
    model = tmp_path / "arm.sdf"
    model.write_text(f'<sdf version="1.7"><model name="arm">{links}{joints}</model></sdf>')
    scene = _build(RobotSpec(model=str(model), base_frame="l0", paddle_frame="l7"))
    assert [j.name() for j in scene.robot.arm_joints] == [f"j{i}" for i in range(1, 8)]
    assert scene.robot.effort["j1"] == 40.0
    text = resolve_model(Parser(MultibodyPlant(0.0)), RobotSpec(model=str(model))).read_text()
    assert ".stl" not in text and text.count(str(_cache / "meshes")) == 8


def test_missing_velocity_limits_are_refused_naming_the_field(tmp_path: Path) -> None:
    """An arm joint without a velocity limit (a MuJoCo file: the Kinova Gen3's) is refused
    naming robot.velocity_limits and every joint that lacks one; the catalogue's section,
    which gives the manufacturer's speeds, loads with them; a named joint that is not an arm
    joint, or a speed that is not a positive number, is refused naming it."""
    spec = load_scenario("kinova_gen3", CATALOGUE, describe=False).robot
    given = dict(spec.velocity_limits)
    scene = _build(spec)
    assert [j.velocity_upper_limits()[0] for j in scene.robot.arm_joints] == list(given.values())
    spec.velocity_limits = {k: v for k, v in given.items() if k != "Actuator6"}
    with pytest.raises(ModelError, match=r"robot.velocity_limits: .* Actuator6; give each"):
        _build(spec)
    spec.velocity_limits = {}
    with pytest.raises(ModelError, match=r"Actuator1, Actuator2, .*, Actuator7;"):
        _build(spec)
    spec.velocity_limits = {**given, "Actuator9": 1.0}
    with pytest.raises(ModelError, match=r"'Actuator9' is not an arm joint"):
        _build(spec)
    spec.velocity_limits = {**given, "Actuator1": -1.0}
    with pytest.raises(ModelError, match=r"velocity_limits.Actuator1: needs a finite speed"):
        _build(spec)
    model = tmp_path / "chain.urdf"
    model.write_text(_chain_urdf(7))
    faster = RobotSpec(model=str(model), base_frame="l0", paddle_frame="l7",
                       velocity_limits={"j7": 5.0})
    limits = [j.velocity_upper_limits()[0] for j in _build(faster).robot.arm_joints]
    assert limits == [3.0] * 6 + [5.0]


def _box_link_urdf(obj: Path, izz: float) -> str:
    """A 7-joint chain whose tip link l7 (1 kg, centre of mass at its origin) is a 0.1 m box
    mesh with principal moments (izz, izz, izz)."""
    text = _chain_urdf(7)
    tip = (f'<link name="l7"><inertial><mass value="1"/><inertia ixx="{izz}" iyy="{izz}" '
           f'izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><mesh '
           f'filename="{obj}"/></geometry></collision></link>')
    start = text.index('<link name="l7">')
    return text[:start] + tip + text[text.index("</link>", start) + len("</link>"):]


def test_placeholder_inertia_is_warned_or_replaced_by_the_meshes(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """A link whose principal moment exceeds what any body of its mass inside its meshes can
    have (m R^2, R the farthest vertex from the centre of mass) is warned about naming the
    link; with robot.fix_inertia it gets its mesh's uniform inertia at the same mass (a 0.1 m
    cube of 1 kg: m a^2 / 6 about every axis); a plausible inertia is kept as written."""
    import trimesh

    obj = tmp_path / "cube.obj"
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(obj)
    model = tmp_path / "chain.urdf"
    model.write_text(_box_link_urdf(obj, 0.1))  # bound: 1 kg x (0.0866 m)^2 = 0.0075
    spec = RobotSpec(model=str(model), base_frame="l0", paddle_frame="l7")

    def tip_moment(scene) -> float:
        body = scene.plant.GetBodyByName("l7")
        return float(body.default_rotational_inertia().CalcPrincipalMomentsOfInertia()[2])

    with caplog.at_level(logging.WARNING, logger="pingpong"):
        assert tip_moment(_build(spec)) == pytest.approx(0.1)
    assert "link 'l7'" in caplog.text and "robot.fix_inertia: true" in caplog.text
    spec.fix_inertia = True
    assert tip_moment(_build(spec)) == pytest.approx(1.0 * 0.1**2 / 6.0, rel=1e-6)
    model.write_text(_box_link_urdf(obj, 0.002))
    assert tip_moment(_build(spec)) == pytest.approx(0.002)


def test_near_arm_links_do_not_collide_farther_ones_do() -> None:
    """The Panda's panda_link5 and panda_hand (two joints apart) overlap at 0.47 rad of joint
    6, inside its limits: no contact is reported between them there; links three or more
    joints apart (panda_link0 and panda_link4) keep their collisions, adjacent ones stay
    filtered."""
    spec = load_scenario("franka_panda", CATALOGUE, describe=False).robot
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=0.001, robot=spec)
    diagram = builder.Build()
    context = scene.plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
    scene.plant.SetPositions(context, [0.96, -0.92, 0.1, -1.51, 0.09, 0.47, -0.06])
    query = scene.plant.get_geometry_query_input_port().Eval(context)
    inspector = query.inspector()

    def body(geometry_id) -> str:
        return scene.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()

    assert not [(body(p.id_A), body(p.id_B)) for p in query.ComputePointPairPenetration()]

    def filtered(a: str, b: str) -> bool:
        ga = scene.plant.GetCollisionGeometriesForBody(scene.plant.GetBodyByName(a))
        gb = scene.plant.GetCollisionGeometriesForBody(scene.plant.GetBodyByName(b))
        return inspector.CollisionFiltered(ga[0], gb[0])

    assert filtered("panda_link5", "panda_hand") and filtered("panda_link3", "panda_link4")
    assert not filtered("panda_link0", "panda_link4")
    assert not filtered("panda_link2", "panda_hand")
