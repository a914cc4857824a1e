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
