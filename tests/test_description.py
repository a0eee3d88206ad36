"""Reading a URDF and its structural rules: each broken rule is named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import assert_urdf_refused

from twmm_wbc import RobotDescriptionError, TwmmInputError, load_robot, make_urdf
from twmm_wbc.robot.description import default_urdf_path, parse_urdf, read_urdf
from twmm_wbc.sim.plant.sagittal_model import sagittal_model


def test_missing_urdf(tmp_path):
    with pytest.raises(RobotDescriptionError, match="no such file"):
        load_robot(tmp_path / "nope.urdf")


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda s: s.replace("<robot", "<robt", 1), "XML|<robot>"),
        (lambda s: s[: len(s) // 2], "XML"),
        (lambda s: s.replace('link name="body"', 'link name="torso"').replace(
            'link="body"', 'link="torso"'), "body"),
        (lambda s: s.replace("right_wheel_joint", "rear_wheel_joint"), "right_wheel_joint"),
        (lambda s: s.replace('<cylinder radius="0.2"', '<box size="0.1 0.1 0.1"', 4)
         .replace('length="0.04"/>', "/>"), "cylinder"),
    ],
)  # fmt: skip
def test_malformed_urdf_is_named(tmp_path, mutate, match):
    assert_urdf_refused(tmp_path, mutate(make_urdf()), match)


@pytest.mark.parametrize(
    "mutate",
    [
        lambda s: s.replace('<child link="left_wheel"/>', "", 1),
        lambda s: s.replace('<cylinder radius="0.2"', '<cylinder radius="abc"'),
        lambda s: s.replace('<origin xyz="0 0.43 0"', '<origin xyz="0 left 0"', 1),
    ],
)
def test_malformed_elements_raise_description_error(tmp_path, mutate):
    path = tmp_path / "bad.urdf"
    text = mutate(make_urdf())
    assert text != make_urdf()
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match="urdf"):
        load_robot(path)


def test_text_and_file_read_alike(tmp_path):
    """The same facts from the text alone (no file) as from the shipped file."""
    from_file = read_urdf(default_urdf_path())
    from_text = parse_urdf(make_urdf(), "make_urdf()")
    assert from_text.text == from_file.text
    assert from_text.R == pytest.approx(0.20) and from_text.R == from_file.R
    assert from_text.tread == pytest.approx(0.86) and from_text.tread == from_file.tread
    assert from_text.link_coms.keys() == from_file.link_coms.keys()
    np.testing.assert_array_equal(from_text.link_coms["link1"], [0.0, 0.0, 0.10])
    with pytest.raises(RobotDescriptionError, match=r"made-up source.*XML"):
        parse_urdf("<robot", "made-up source")


def test_load_robot_takes_the_xml_text_as_well_as_a_path(tmp_path):
    """A str that starts with '<' (after blanks) or contains '<robot' is the URDF itself."""
    text = make_urdf()
    path = tmp_path / "twmm.urdf"
    path.write_text(text)
    from_path = sagittal_model(load_robot(path))
    for given in (text, "\n  " + text, text.split("?>", 1)[1]):
        robot = sagittal_model(load_robot(given))
        assert robot.urdf_path is None and robot.urdf_text == given.lstrip()
        assert robot.total_mass == from_path.total_mass and robot.n_arm == 3
    # a str that is a path stays a path
    assert sagittal_model(load_robot(str(path))).urdf_path == path
    with pytest.raises(RobotDescriptionError, match=r"the URDF text.*XML"):
        load_robot("<robot")


def test_a_name_no_file_can_have_says_what_is_expected(tmp_path):
    """Neither a file nor XML: one line naming the problem, not an OSError echoing it all (a
    bare name is not a path: load_robot says what a robot spec may be)."""
    with pytest.raises(RobotDescriptionError, match=r"cannot read .*5000 characters.*expected"):
        load_robot(Path("x" * 5000))
    with pytest.raises(TwmmInputError, match=r"5000 characters\) is not a robot spec.*'paper'"):
        load_robot("x" * 5000)
    with pytest.raises(RobotDescriptionError, match="is not a file"):
        load_robot(tmp_path)
