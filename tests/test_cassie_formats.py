"""The MJCF Cassie's knee loop as a sub-mechanism (tests/data/pinocchio/closed_chain.xml,
--base left-hip-pitch --platform left-tarsus, the knee actuated) against the same loop
written as URDF + sidecar (tests/data/cassie-mjcf-knee/knee.urdf)."""

from __future__ import annotations

import numpy as np
import pytest

from gcasing.loops import mount, read_loop_model
from gcasing.loopsing import LoopSession
from gcasing.topology import find_topology, gca_walk, sub_mechanism

MJCF = "tests/data/pinocchio/closed_chain.xml"
URDF = "tests/data/cassie-mjcf-knee/knee.urdf"
KNEE = (-0.7853981633974483, -0.9, -1.1, -1.4)  # the MJCF ref (-45°), then moved


def _walk(path: str, configuration: dict[str, float] | None = None):  # type: ignore[no-untyped-def]
    lm = read_loop_model(path)
    q0 = None if configuration is None else lm.configuration(configuration)
    start = LoopSession.open(lm, q0).start.q
    topo = find_topology(lm, "left-hip-pitch", "left-tarsus")
    sub = sub_mechanism(lm, topo, ["left-knee"])
    topo = find_topology(sub, "left-hip-pitch", "left-tarsus")
    qs = [start]
    for value in KNEE[1:]:
        qs.append(mount(sub, qs[-1], {"left-knee": value}).q)
    return sub, qs, gca_walk(sub, topo, qs, tol=1e-9, reference=start)


def test_mjcf_sub_mechanism_and_urdf_agree() -> None:
    mj, mj_q, mj_gca = _walk(MJCF)
    ref = read_loop_model(MJCF)
    tarsus = ref.joint_values(ref.file_configuration(), ["left-tarsus"])
    ur, ur_q, ur_gca = _walk(URDF, {"left-knee": KNEE[0], **tarsus})
    assert mj.joints == ("left-achilles-rod", "left-knee", "left-tarsus")  # springs held
    assert len(mj.loops) == 1
    dets = []
    for a, b, qa, qb in zip(mj_gca, ur_gca, mj_q, ur_q, strict=True):
        ra, rb = a.result, b.result
        assert (ra.kind, ra.klass) == (rb.kind, rb.klass) == ("none", "general")
        assert abs(abs(ra.det) - abs(rb.det)) < 1e-9
        assert abs(ra.sigma_ratio - rb.sigma_ratio) < 1e-9
        knee = mj.joint_values(qa, ["left-knee"])["left-knee"]
        assert abs(knee - ur.joint_values(qb, ["left-knee"])["left-knee"]) < 1e-9
        # Independent geometry: each closed configuration closes its loop to 1e-9.
        assert np.max(np.abs(mj.residual(qa))) < 1e-9
        assert np.max(np.abs(ur.residual(qb))) < 1e-9
        dets.append(ra.det)
    assert len({round(d, 6) for d in dets}) == len(dets)  # not hollow


@pytest.mark.parametrize("path", [MJCF, URDF])
def test_closure_verdicts(path: str) -> None:
    lm = read_loop_model(path)
    topo = find_topology(lm, "left-hip-pitch", "left-tarsus")
    sub = sub_mechanism(lm, topo, ["left-knee"])
    ref = read_loop_model(MJCF)
    tarsus = ref.joint_values(ref.file_configuration(), ["left-tarsus"])
    q0 = lm.configuration({"left-knee": KNEE[0], **tarsus})
    session = LoopSession.open(sub, q0 if path == URDF else None)
    (pose,) = session.walk([{}])
    assert pose.status == "closed"
    assert session.generic.mobility == 1
