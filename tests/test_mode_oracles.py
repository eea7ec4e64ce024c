"""The working-mode oracles (``tests/mode_oracles.py``) checked among themselves.

Each robot's inverse kinematics closes its legs in every working mode and names them by
the sign the mode is defined by; the five-bar's forward kinematics gives back the end
point its inverse kinematics started from (in one of its two assembly modes); each
Jacobian pair ``A t + B q̇ = 0`` holds for finite differences of the inverse
kinematics; the closed-form singular sets agree with ``det A`` and ``B``; the 3-RPR
oracle's description of its geometry is the robot file. No gcasing code is used here
but the loader's expansion of that file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests import mode_oracles as mo
from tests.oracles import first_root

SEED = 20240624
FD_STEP = 1e-6
FD_TOL = 1e-7  # central differences: O(h²) ≈ 1e-12 truncation, 1e-16/1e-6 rounding


def random_rotation_task(rng: np.random.Generator, span: float = 0.6) -> np.ndarray:
    return rng.uniform(-span, span, 3)


def sph_rotations(count: int, seed: int = SEED) -> list[np.ndarray]:
    """Random generic orientations every leg reaches (with margin)."""
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    while len(out) < count:
        rotation = mo.rotation_zyx(*random_rotation_task(rng))
        if mo.sph_reachable(rotation, margin=0.05):
            out.append(rotation)
    return out


def rpr_poses(count: int, seed: int = SEED) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [mo.RPR_HOME + rng.uniform([-0.1, -0.1, -0.6], [0.1, 0.1, 0.6]) for _ in range(count)]


def fb_points(count: int, seed: int = SEED) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    while len(out) < count:
        point = mo.FB_HOME + rng.uniform(-0.12, 0.12, 2)
        if mo.fb_reachable(point, margin=0.05):
            out.append(point)
    return out


# --- spherical 3-RRR --------------------------------------------------------------------


def test_sph_reference_is_the_file_s_configuration() -> None:
    """At the reference every motor is at 0 in the reference modes, the other mode's
    motors are not, and each leg's mode is the sign of det[u, v, w]."""
    rotation = np.eye(3)
    assert np.allclose(mo.sph_actuators(rotation, mo.SPH_REFERENCE_MODES), 0.0, atol=1e-15)
    assert np.all(np.abs(mo.sph_actuators(rotation, ("elbow+",) * 3)) > 0.1)
    assert np.all(mo.sph_serial(rotation, mo.SPH_REFERENCE_MODES) < 0)


@pytest.mark.parametrize("k", range(6))
def test_sph_inverse_kinematics_closes_every_mode(k: int) -> None:
    rotation = sph_rotations(6)[k]
    found = set()
    for modes in mo.all_modes(mo.ELBOWS, 3):
        motors = mo.sph_actuators(rotation, modes)
        _, v, w = mo.sph_axes(rotation, modes)
        # The chain closes: v at α1 from u and at α2 from the platform axis w.
        assert np.allclose(v @ mo.Z, np.cos(mo.SPH_ALPHA1), atol=1e-14)
        assert np.allclose(np.einsum("ij,ij->i", v, w), np.cos(mo.SPH_ALPHA2), atol=1e-14)
        # v is the motor's turn of the reference's v.
        turned = np.array(
            [
                mo.rotation_about(mo.Z, motors[i]) @ mo.sph_intermediate(mo.SPH_THETA_REF)[i]
                for i in range(3)
            ]
        )
        assert np.allclose(turned, v, atol=1e-14)
        assert mo.sph_mode_of(rotation, motors) == modes
        assert np.all(np.sign(mo.sph_serial(rotation, modes)) == [mo.SIGN[m] for m in modes])
        found.add(tuple(np.round(motors, 9)))
    assert len(found) == 8


@pytest.mark.parametrize("k", range(4))
def test_sph_jacobians_against_finite_differences(k: int) -> None:
    rotation = sph_rotations(4)[k]
    rng = np.random.default_rng(SEED + k)
    omega = mo.unit(rng.normal(size=3))
    for modes in mo.all_modes(mo.ELBOWS, 3):
        plus = mo.sph_actuators(mo.rotation_about(omega, FD_STEP) @ rotation, modes)
        minus = mo.sph_actuators(mo.rotation_about(omega, -FD_STEP) @ rotation, modes)
        rates = mo.wrap(plus - minus) / (2 * FD_STEP)
        A, B = mo.sph_jacobians(rotation, modes)
        assert np.allclose(A @ omega + B @ rates, 0.0, atol=FD_TOL), modes
        assert mo.sph_type2(rotation, modes) == pytest.approx(np.linalg.det(mo.unit(A)), abs=1e-14)


def test_sph_abs_det_does_not_depend_on_rz() -> None:
    """Turning the platform about the motors' common axis turns every axis with it."""
    rng = np.random.default_rng(SEED)
    for rotation in sph_rotations(4):
        for modes in (mo.SPH_REFERENCE_MODES, ("elbow+", "elbow-", "elbow+")):
            det = mo.sph_type2(rotation, modes)
            for rz in rng.uniform(-np.pi, np.pi, 3):
                turned = mo.rotation_about(mo.Z, rz) @ rotation
                assert mo.sph_type2(turned, modes) == pytest.approx(det, abs=1e-13)


def test_sph_modes_differ_in_det() -> None:
    """Another mode's |det| is another number (why a silent mode change misleads)."""
    rotation = sph_rotations(1)[0]
    dets = {m: abs(mo.sph_type2(rotation, m)) for m in mo.all_modes(mo.ELBOWS, 3)}
    assert len({round(d, 6) for d in dets.values()}) > 4


# --- planar 3-RPR -----------------------------------------------------------------------


@pytest.mark.parametrize("k", range(6))
def test_rpr_inverse_kinematics_every_mode(k: int) -> None:
    pose = rpr_poses(6)[k]
    pivots = mo.rpr_pivots(pose)
    for modes in mo.all_modes(mo.LENGTHS, 3):
        s = mo.rpr_lengths(pose, modes)
        assert np.allclose(np.abs(s), np.linalg.norm(pivots - mo.RPR_BASE, axis=1))
        assert np.all(np.sign(s) == [mo.SIGN[m] for m in modes])
        assert np.allclose(mo.rpr_actuators(pose, modes), s - mo.RPR_LENGTH_REF)
        # The slider, turned by the base joint, carries B_i to A_i + s_i e_i.
        e = (pivots - mo.RPR_BASE) / s[:, None]
        assert np.allclose(mo.RPR_BASE + s[:, None] * e, pivots)
    assert np.allclose(mo.rpr_actuators(mo.RPR_HOME, mo.RPR_REFERENCE_MODES), 0.0, atol=1e-15)


@pytest.mark.parametrize("k", range(4))
def test_rpr_jacobians_against_finite_differences(k: int) -> None:
    pose = rpr_poses(4)[k]
    rng = np.random.default_rng(SEED + k)
    twist = rng.normal(size=3)
    for modes in mo.all_modes(mo.LENGTHS, 3):
        plus = mo.rpr_actuators(pose + FD_STEP * twist, modes)
        minus = mo.rpr_actuators(pose - FD_STEP * twist, modes)
        A, B = mo.rpr_jacobians(pose, modes)
        assert np.allclose(A @ twist + B @ ((plus - minus) / (2 * FD_STEP)), 0.0, atol=FD_TOL)


@pytest.mark.parametrize("k", range(4))
def test_rpr_det_a_is_the_determinant_of_the_leg_lines(k: int) -> None:
    pose = rpr_poses(4)[k]
    A, _ = mo.rpr_jacobians(pose, mo.RPR_REFERENCE_MODES)
    assert np.linalg.det(A) == pytest.approx(np.linalg.det(mo.rpr_lines(pose)), rel=1e-12)


@pytest.mark.parametrize("k", range(4))
def test_rpr_actuation_singularity_is_concurrent_lines(k: int) -> None:
    """At a root of det A along a random direction, the meet of lines 1 and 2 lies on 3."""
    rng = np.random.default_rng(SEED + k)
    pose = rpr_poses(4)[k]
    direction = mo.unit(rng.normal(size=2))

    def det_along(t: float) -> float:
        return float(
            np.linalg.det(
                mo.rpr_jacobians(pose + t * np.r_[direction, 0.0], mo.RPR_REFERENCE_MODES)[0]
            )
        )

    t = first_root(det_along, 0.0, 1.5, samples=1500)
    at = pose + t * np.r_[direction, 0.0]
    lines = mo.rpr_lines(at) / np.linalg.norm(mo.rpr_lines(at)[:, :2], axis=1, keepdims=True)
    meet = np.cross(lines[0], lines[1])
    assert abs(lines[2] @ meet) <= 1e-12 * np.linalg.norm(meet)
    assert abs(mo.rpr_concurrency(at)) <= 1e-12


# --- five-bar ---------------------------------------------------------------------------


def test_fb_reference_is_the_file_s_configuration() -> None:
    assert np.allclose(mo.fb_actuators(mo.FB_HOME, mo.FB_REFERENCE_MODES), 0.0, atol=1e-15)
    assert mo.fb_mode_of(mo.FB_HOME, np.zeros(2)) == mo.FB_REFERENCE_MODES


@pytest.mark.parametrize("k", range(6))
def test_fb_inverse_then_forward_kinematics(k: int) -> None:
    """Every working mode's motors put the end point back at P through the forward
    kinematics, in the assembly mode the sign of det A names; the other assembly mode is
    another end point."""
    point = fb_points(6)[k]
    found = set()
    for modes in mo.all_modes(mo.ELBOWS, 2):
        motors = mo.fb_actuators(point, modes)
        b = mo.fb_elbows(point, modes)
        assert np.allclose(np.linalg.norm(b - mo.FB_BASE, axis=1), mo.FB_PROXIMAL)
        assert np.allclose(np.linalg.norm(point - b, axis=1), mo.FB_DISTAL)
        assert mo.fb_mode_of(point, motors) == modes
        assert np.all(np.sign(mo.fb_serial(point, modes)) == [mo.SIGN[m] for m in modes])
        ends = mo.fb_forward(motors)
        assembly = mo.fb_assembly_of(point, motors)
        assert np.allclose(ends[assembly], point, atol=1e-13)
        other = "assembly-" if assembly == "assembly+" else "assembly+"
        assert np.linalg.norm(ends[other] - point) > 1e-3
        A, _ = mo.fb_jacobians(point, modes)
        assert np.sign(np.linalg.det(A)) == (1 if assembly == "assembly+" else -1)
        found.add(tuple(np.round(motors, 9)))
    assert len(found) == 4


@pytest.mark.parametrize("k", range(4))
def test_fb_jacobians_against_finite_differences(k: int) -> None:
    point = fb_points(4)[k]
    rng = np.random.default_rng(SEED + k)
    velocity = rng.normal(size=2)
    for modes in mo.all_modes(mo.ELBOWS, 2):
        plus = mo.fb_actuators(point + FD_STEP * velocity, modes)
        minus = mo.fb_actuators(point - FD_STEP * velocity, modes)
        A, B = mo.fb_jacobians(point, modes)
        rates = mo.wrap(plus - minus) / (2 * FD_STEP)
        assert np.allclose(A @ velocity + B @ rates, 0.0, atol=FD_TOL)
        # The closed-form sets are det A and B's entries, normalised.
        b = mo.fb_elbows(point, modes)
        assert np.linalg.det(A) == pytest.approx(
            mo.fb_type2(point, modes) * mo.FB_DISTAL[0] * np.linalg.norm(b[1] - b[0]),
            rel=1e-12,
        )
        assert np.allclose(-np.diag(B), mo.fb_serial(point, modes) * mo.FB_PROXIMAL * mo.FB_DISTAL)


def test_rpr_description_is_the_file() -> None:
    """The oracle's description of its own geometry is ``planar-3rpr.yaml`` expanded."""
    from tests.robotfiles import read_description

    path = mo_path("planar-3rpr.yaml")
    theirs = read_description(path)
    ours = mo.rpr_description(mo.RPR)
    assert theirs["motion"] == ours["motion"] and theirs["task"] == ours["task"]
    assert theirs["home"] == pytest.approx(ours["home"])
    for mine, file_leg in zip(ours["legs"], theirs["legs"], strict=True):
        np.testing.assert_allclose(mine["attachment"], file_leg["attachment"], atol=1e-12)
        for joint, file_joint in zip(mine["joints"], file_leg["joints"], strict=True):
            assert (joint["name"], joint["type"]) == (file_joint["name"], file_joint["type"])
            assert joint.get("actuated", False) == file_joint.get("actuated", False)
            np.testing.assert_allclose(joint["point"], file_joint["point"], atol=1e-12)
            np.testing.assert_allclose(joint["axis"], file_joint["axis"], atol=1e-12)


def mo_path(name: str) -> Path:
    return Path(__file__).resolve().parent / "data" / "modes" / name


def test_sph_description_is_the_file() -> None:
    from tests.robotfiles import read_description

    theirs = read_description(mo_path("spherical-3rrr.yaml"))
    ours = mo.sph_description(mo.SPH)
    assert theirs["motion"] == ours["motion"] and theirs["task"] == ours["task"]
    np.testing.assert_allclose(mo.wrap(mo.SPH.theta_ref - mo.SPH_THETA_REF), 0.0, atol=1e-15)
    for mine, file_leg in zip(ours["legs"], theirs["legs"], strict=True):
        np.testing.assert_allclose(mine["attachment"], file_leg["attachment"], atol=1e-12)
        for joint, file_joint in zip(mine["joints"], file_leg["joints"], strict=True):
            assert (joint["name"], joint["type"]) == (file_joint["name"], file_joint["type"])
            assert joint.get("actuated", False) == file_joint.get("actuated", False)
            np.testing.assert_allclose(joint["point"], file_joint["point"], atol=1e-12)
            np.testing.assert_allclose(joint["axis"], file_joint["axis"], atol=1e-12)


@pytest.mark.parametrize("k", range(4))
def test_random_sph_geometry_closes_and_differentiates(k: int) -> None:
    """A random coaxial spherical 3-RRR: every mode closes its legs, is named by its
    sign, satisfies A ω + B θ̇ = 0, and keeps |det A| under turns about z."""
    rng = np.random.default_rng(SEED + 30 + k)
    geometry = mo.random_sph(rng)
    assert np.allclose(mo.sph_actuators(np.eye(3), geometry.reference_modes, geometry), 0.0)
    omega = mo.unit(rng.normal(size=3))
    for modes in mo.all_modes(mo.ELBOWS, 3):
        rotation = mo.rotation_zyx(*rng.uniform(-0.1, 0.1, 3))
        if not mo.sph_reachable(rotation, 0.05, geometry):
            continue
        _, v, w = mo.sph_axes(rotation, modes, geometry)
        assert np.allclose(v @ mo.Z, np.cos(geometry.alpha1), atol=1e-14)
        assert np.allclose(np.einsum("ij,ij->i", v, w), np.cos(geometry.alpha2), atol=1e-14)
        motors = mo.sph_actuators(rotation, modes, geometry)
        assert mo.sph_mode_of(rotation, motors, geometry) == modes
        plus = mo.sph_actuators(mo.rotation_about(omega, FD_STEP) @ rotation, modes, geometry)
        minus = mo.sph_actuators(mo.rotation_about(omega, -FD_STEP) @ rotation, modes, geometry)
        A, B = mo.sph_jacobians(rotation, modes, geometry)
        assert np.allclose(A @ omega + B @ (mo.wrap(plus - minus) / (2 * FD_STEP)), 0, atol=FD_TOL)
        turned = mo.rotation_about(mo.Z, float(rng.uniform(-np.pi, np.pi))) @ rotation
        assert mo.sph_type2(turned, modes, geometry) == pytest.approx(
            mo.sph_type2(rotation, modes, geometry), abs=1e-13
        )
