"""URDF files and arguments that are physically invalid are refused, naming the file and the part.

Hostile files are made from the shipped PUMA 560 file by editing its XML text.
Before: a negative mass loaded (eig(M) down to -4e60); NaN masses and missing
inertia values were taken as 0 by urdfdom (an error printed, the load went
on); a file with no movable joint gave a numba TypingError; a continuous joint
was silently locked (and locked at a wrong pose when given an angle); a
2-vector gravity gave a Boost error; an unaligned axis gave an AttributeError.
"""

import re

import numpy as np
import pytest

from fosmc import robots
from fosmc.robots import URDFError, URDFRobot

pin = pytest.importorskip("pinocchio")

SHIPPED = robots.example_urdf("puma560")
TEXT = SHIPPED.read_text()


def _block(text, tag, name):
    """The span of ``<tag name="name"> ... </tag>`` in ``text``."""
    m = re.search(rf'<{tag} name="{name}"[^>]*>.*?</{tag}>', text, flags=re.S)
    assert m, (tag, name)
    return m.span()


def edit(text, tag, name, old, new):
    """Replace ``old`` by ``new`` (once) inside element ``tag`` named ``name``."""
    a, b = _block(text, tag, name)
    part = text[a:b]
    assert old in part, (old, part)
    return text[:a] + part.replace(old, new, 1) + text[b:]


def consistent(text=TEXT):
    """The shipped PUMA with links 1 and 3 made physically consistent (massless link 1
    with a rotor inertia, and link 3's moments breaking the triangle inequality)."""
    text = edit(text, "link", "link1", '<mass value="0"/>', '<mass value="1"/>')
    text = edit(text, "link", "link1", 'ixx="0"', 'ixx="0.2"')
    text = edit(text, "link", "link1", 'iyy="1.3122898098291254e-33"', 'iyy="0.2"')
    return edit(text, "link", "link3", 'izz="0.085999999999999993"', 'izz="0.078"')


def write(tmp_path, text, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def refused(path, match, **kw):
    with pytest.raises(URDFError, match=match) as info:
        URDFRobot.from_urdf(path, **kw)
    assert str(path) in str(info.value)
    return str(info.value)


# --- the reference files -----------------------------------------------------------


def test_consistent_copy_loads_with_the_physical_check(tmp_path):
    robot = URDFRobot.from_urdf(write(tmp_path, consistent()))
    assert robot.n_dof == 6


def test_shipped_file_loads_by_default_and_is_refused_when_checked_physically():
    assert URDFRobot.from_urdf(SHIPPED).n_dof == 6
    refused(SHIPPED, r"link 'link1': mass 0 with a nonzero inertia", check_inertia="physical")


def test_copy_of_the_shipped_file_is_checked_physically(tmp_path):
    path = write(tmp_path, TEXT)
    msg = refused(path, r"link 'link1': mass 0 with a nonzero inertia .* not physically possible")
    assert 'check_inertia="psd"' in msg
    assert URDFRobot.from_urdf(path, check_inertia="psd").n_dof == 6


def test_link3_of_the_shipped_file_breaks_the_triangle_inequality(tmp_path):
    text = edit(TEXT, "link", "link1", '<mass value="0"/>', '<mass value="1"/>')
    text = edit(text, "link", "link1", 'ixx="0"', 'ixx="0.2"')
    text = edit(text, "link", "link1", 'iyy="1.3122898098291254e-33"', 'iyy="0.2"')
    refused(write(tmp_path, text), r"link 'link3': the principal moments .* triangle inequality")


def test_unknown_check_inertia():
    with pytest.raises(ValueError, match="unknown check_inertia 'strict'"):
        URDFRobot.from_urdf(SHIPPED, check_inertia="strict")


# --- masses and inertias -----------------------------------------------------------


@pytest.mark.parametrize("mode", ["physical", "psd"])
def test_negative_mass(tmp_path, mode):
    text = edit(
        consistent(), "link", "link2", 'mass value="17.399999999999999"', 'mass value="-17.4"'
    )
    refused(write(tmp_path, text), r"link 'link2': mass must be >= 0, got -17.4 kg",
            check_inertia=mode)  # fmt: skip


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400"])
@pytest.mark.parametrize("mode", ["physical", "psd"])
def test_non_finite_mass(tmp_path, value, mode):
    # before: urdfdom printed "mass [nan] is not a float" and took mass 0 and inertia 0
    text = edit(consistent(), "link", "link2", 'value="17.399999999999999"', f'value="{value}"')
    refused(write(tmp_path, text), rf"link 'link2': value='{value}' must be finite",
            check_inertia=mode)  # fmt: skip


def test_zero_mass_with_inertia(tmp_path):
    text = edit(consistent(), "link", "link2", 'value="17.399999999999999"', 'value="0"')
    path = write(tmp_path, text)
    refused(path, r"link 'link2': mass 0 with a nonzero inertia")
    assert URDFRobot.from_urdf(path, check_inertia="psd").n_dof == 6


@pytest.mark.parametrize("mode", ["physical", "psd"])
def test_inertia_with_a_negative_moment(tmp_path, mode):
    text = edit(consistent(), "link", "link2", 'ixx="0.13"', 'ixx="-0.13"')
    refused(write(tmp_path, text), r"link 'link2': the inertia tensor is not positive semidefinite",
            check_inertia=mode)  # fmt: skip


def test_inertia_with_large_products_is_not_positive_semidefinite(tmp_path):
    text = edit(consistent(), "link", "link2", 'ixy="0"', 'ixy="0.5"')  # |ixy| > sqrt(ixx iyy)
    refused(write(tmp_path, text), r"link 'link2': the inertia tensor is not positive semidefinite")


def test_inertia_not_positive_definite(tmp_path):
    text = edit(consistent(), "link", "link2", 'ixx="0.13"', 'ixx="0"')
    path = write(tmp_path, text)
    refused(path, r"link 'link2': the inertia tensor of a body of mass 17.4 kg must be positive "
                  r"definite")  # fmt: skip
    assert URDFRobot.from_urdf(path, check_inertia="psd").n_dof == 6


def test_triangle_inequality(tmp_path):
    text = edit(consistent(), "link", "link2", 'izz="0.53900000000000003"', 'izz="1.0"')
    path = write(tmp_path, text)
    msg = refused(path, r"link 'link2': the principal moments .* break the triangle inequality")
    assert "the largest, 1, exceeds the sum of the others, 0.654" in msg
    assert URDFRobot.from_urdf(path, check_inertia="psd").n_dof == 6


def test_triangle_inequality_at_equality_within_rounding_is_accepted(tmp_path):
    # a thin disk: Izz = Ixx + Iyy, written with rounding
    text = edit(consistent(), "link", "link2", 'izz="0.53900000000000003"', 'izz="0.6540000001"')
    assert URDFRobot.from_urdf(write(tmp_path, text)).n_dof == 6


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('<mass value="17.399999999999999"/>', "", r"link 'link2': <inertial> has no <mass>"),
        ('ixy="0" ', "", r"link 'link2': <inertia> has no ixy= value"),
        ('ixx="0.13"', 'ixx="abc"', r"link 'link2': ixx='abc' is not 1 number"),
        ('ixz="0"', 'ixz="nan"', r"link 'link2': ixz='nan' must be finite"),
        ('xyz="0.068000000000000005 0.0060000000000000001 0.22750000000000001"',
         'xyz="0.068 nan 0.2275"', r"link 'link2' <origin>: xyz='0.068 nan 0.2275' must be finite"),
        ('rpy="0 0 0"', 'rpy="0 0"', r"link 'link2' <origin>: rpy='0 0' must hold 3 number"),
    ],
)  # fmt: skip
def test_malformed_or_non_finite_inertial(tmp_path, old, new, match):
    # before: a missing mass or inertia value was an urdfdom error message and a zero
    refused(write(tmp_path, edit(consistent(), "link", "link2", old, new)), match)


def test_missing_inertia_element(tmp_path):
    text = consistent()
    a, b = _block(text, "link", "link2")
    part = re.sub(r"<inertia [^>]*/>", "", text[a:b])
    refused(
        write(tmp_path, text[:a] + part + text[b:]), r"link 'link2': <inertial> has no <inertia>"
    )


def test_joint_that_moves_nothing_makes_the_mass_matrix_singular(tmp_path):
    text = edit(consistent(), "link", "link6", 'value="0.089999999999999997"', 'value="0"')
    text = edit(text, "link", "link6", 'ixx="0.00014999999999999999"', 'ixx="0"')
    text = edit(text, "link", "link6", 'iyy="0.00014999999999999999"', 'iyy="0"')
    text = edit(text, "link", "link6", 'izz="4.0000000000000003e-05"', 'izz="0"')
    path = write(tmp_path, text)  # link 6 is now a massless frame: joint 6 moves nothing
    refused(path, r"mass matrix is singular \(joint 'joint6' moves no mass or inertia")
    rotor = URDFRobot.from_urdf(path, armature=[0, 0, 0, 0, 0, 1e-4])  # a rotor does
    assert np.linalg.eigvalsh(rotor.mass_matrix(np.zeros(6))).min() > 0


# --- joints ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("joint", "old", "new", "match"),
    [
        ("joint2", 'xyz="0 0 0.67182999999999993"', 'xyz="0 0 nan"',
         r"joint 'joint2' <origin>: xyz='0 0 nan' must be finite"),
        ("joint2", 'rpy="1.5707963267948966 0 0"', 'rpy="inf 0 0"',
         r"joint 'joint2' <origin>: rpy='inf 0 0' must be finite"),
        ("joint3", '<axis xyz="0 0 1"/>', '<axis xyz="0 nan 1"/>',
         r"joint 'joint3' <axis>: xyz='0 nan 1' must be finite"),
        ("joint3", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>',
         r"joint 'joint3': the axis '0 0 0' is zero"),
        ("joint3", '<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>',
         r"joint 'joint3' <axis>: xyz='0 1' must hold 3 number"),
        ("joint4", 'lower="-3.14159"', 'lower="nan"',
         r"joint 'joint4' <limit>: lower='nan' must be finite"),
        ("joint4", 'effort="1000"', 'effort="inf"',
         r"joint 'joint4' <limit>: effort='inf' must be finite"),
        ("joint4", 'lower="-3.14159"', 'lower="4"',
         r"joint 'joint4': limit lower = 4 exceeds upper = 3.14159"),
        ("joint5", "</joint>", '<dynamics damping="nan"/></joint>',
         r"joint 'joint5' <dynamics>: damping='nan' must be finite"),
    ],
)  # fmt: skip
def test_malformed_or_non_finite_joint(tmp_path, joint, old, new, match):
    refused(write(tmp_path, edit(consistent(), "joint", joint, old, new)), match)


@pytest.mark.parametrize("axis", ["0 0 -1", "0 0.6 0.8", "0 0 2"])
def test_unaligned_axis_matches_pinocchio(tmp_path, axis):
    # before: AttributeError: 'JointModel' object has no attribute 'axis'
    text = edit(consistent(), "joint", "joint2", '<axis xyz="0 0 1"/>', f'<axis xyz="{axis}"/>')
    robot = URDFRobot.from_urdf(write(tmp_path, text))
    model = robot._pin_model
    data = model.createData()
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, 6)
    M = pin.crba(model, data, q)
    np.testing.assert_allclose(robot.mass_matrix(q), np.triu(M) + np.triu(M, 1).T, atol=1e-10)
    np.testing.assert_allclose(robot.gravity(q), pin.computeGeneralizedGravity(model, data, q),
                               atol=1e-10)  # fmt: skip


def test_no_movable_joint(tmp_path):
    # before: a numba TypingError
    text = re.sub(r'type="revolute"', 'type="fixed"', consistent())
    refused(write(tmp_path, text), r"no joint to move: the file has no revolute or continuous "
                                   r"joint \(joint1 \(fixed\)")  # fmt: skip


def test_only_prismatic_joints(tmp_path):
    text = re.sub(r'type="revolute"', 'type="prismatic"', consistent())
    refused(write(tmp_path, text), r"no joint to move")


def test_empty_joints(tmp_path):
    refused(write(tmp_path, consistent()), r"joints= is empty; choose at least one of joint1",
            joints=[])  # fmt: skip


def test_joints_as_a_string(tmp_path):
    with pytest.raises(
        TypeError, match=r"joints must be a sequence of joint names, not the string"
    ):
        URDFRobot.from_urdf(write(tmp_path, consistent()), joints="joint1")


def test_duplicate_joint(tmp_path):
    refused(write(tmp_path, consistent()), r"joints= names 'joint1' more than once",
            joints=["joint1", "joint2", "joint1"])  # fmt: skip


def test_joint_both_moving_and_locked(tmp_path):
    refused(write(tmp_path, consistent()), r"joint 'joint1' is both in joints= and in locked=",
            joints=["joint1", "joint2"], locked={"joint1": 0.3})  # fmt: skip


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_locked_position(tmp_path, value):
    refused(write(tmp_path, consistent()), r"locked\['joint4'\] must be a finite number",
            joints=["joint1", "joint2", "joint3"], locked={"joint4": value})  # fmt: skip


# --- continuous joints ------------------------------------------------------------


def _continuous(text):
    for j in ("joint1", "joint4"):
        text = edit(text, "joint", j, 'type="revolute"', 'type="continuous"')
    return text


def test_continuous_joints_move_like_revolute_ones(tmp_path):
    # before: the two continuous joints were silently locked (n_dof 4)
    rev = URDFRobot.from_urdf(write(tmp_path, consistent(), "rev.urdf"))
    cont = URDFRobot.from_urdf(write(tmp_path, _continuous(consistent()), "cont.urdf"))
    assert cont.n_dof == 6 and cont.joint_names == rev.joint_names
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-4, 4, (3, 6))
        np.testing.assert_allclose(cont.mass_matrix(q), rev.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(cont.inverse_dynamics(q, qd, qdd),
                                   rev.inverse_dynamics(q, qd, qdd), atol=1e-10)  # fmt: skip


def test_continuous_joint_can_be_chosen(tmp_path):
    cont = URDFRobot.from_urdf(write(tmp_path, _continuous(consistent())),
                               joints=["joint1", "joint2", "joint4"])  # fmt: skip
    assert cont.joint_names == ["joint1", "joint2", "joint4"]


def test_locked_continuous_joint_is_locked_at_its_angle(tmp_path):
    # before: the angle was written into cos(θ), leaving sin(θ) = 0: a wrong pose
    kw = {"joints": ["joint1", "joint2", "joint3"], "locked": {"joint4": 0.7, "joint5": -0.4}}
    rev = URDFRobot.from_urdf(write(tmp_path, consistent(), "rev.urdf"), **kw)
    cont = URDFRobot.from_urdf(write(tmp_path, _continuous(consistent()), "cont.urdf"), **kw)
    q = np.array([0.3, -0.5, 1.1])
    np.testing.assert_allclose(cont.mass_matrix(q), rev.mass_matrix(q), atol=1e-12)
    np.testing.assert_allclose(cont.gravity(q), rev.gravity(q), atol=1e-10)
    unlocked = URDFRobot.from_urdf(write(tmp_path, consistent(), "rev.urdf"),
                                   joints=["joint1", "joint2", "joint3"])  # fmt: skip
    assert np.max(np.abs(unlocked.gravity(q) - rev.gravity(q))) > 1e-3  # the lock matters


# --- arguments ----------------------------------------------------------------------


@pytest.mark.parametrize("gravity", [(0.0, -9.81), (0.0, 0.0, np.nan), (0, 0, 0, -9.81)])
def test_bad_gravity(gravity):
    # before: a Boost.Python ArgumentError for a 2-vector, NaN accepted
    with pytest.raises(ValueError, match=r"gravity must be 3 finite values"):
        URDFRobot.from_urdf(SHIPPED, gravity=gravity)
    ok = URDFRobot.from_urdf(SHIPPED)
    arrays = {"parent": ok.parent, "R0": ok.R0, "p0": ok.p0, "axis": ok.axis,
              "mass": ok.masses, "com": ok.coms, "inertia": ok.inertias,
              "armature": ok.armature}  # fmt: skip
    with pytest.raises(ValueError, match=r"gravity must be 3 finite values"):
        URDFRobot(arrays, gravity, ok.joint_names)


@pytest.mark.parametrize("armature", [[0, 0, 0, 0, 0, -1.0], [0, 0, 0, 0, 0, np.nan]])
def test_bad_armature(armature):
    refused(SHIPPED, r"armature must be finite and >= 0", armature=armature)


def test_direct_construction_is_checked():
    ok = URDFRobot.from_urdf(SHIPPED)
    arrays = {"parent": ok.parent, "R0": ok.R0, "p0": ok.p0, "axis": ok.axis,
              "mass": ok.masses, "com": ok.coms, "inertia": ok.inertias,
              "armature": ok.armature}  # fmt: skip
    empty = {k: np.asarray(v)[:0] for k, v in arrays.items()}
    with pytest.raises(ValueError, match="at least one moving joint"):
        URDFRobot(empty, (0, 0, -9.81), [])
    bad = arrays | {"mass": np.r_[ok.masses[:-1], np.nan]}
    with pytest.raises(ValueError, match=r"arrays\['mass'\] must be finite"):
        URDFRobot(bad, (0, 0, -9.81), ok.joint_names)
    with pytest.raises(ValueError, match=r"arrays\['com'\] must have shape \(6, 3\)"):
        URDFRobot(arrays | {"com": ok.coms[:, :2]}, (0, 0, -9.81), ok.joint_names)
    with pytest.raises(ValueError, match=r"arrays lacks armature"):
        URDFRobot({k: v for k, v in arrays.items() if k != "armature"}, (0, 0, -9.81),
                  ok.joint_names)  # fmt: skip
