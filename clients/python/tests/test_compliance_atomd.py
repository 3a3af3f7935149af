"""atomd's PredictorService against the compliance suite (atom_gym.compliance), which external
predictors are held to as well (test_external_predictor.py).

The kinds: $ATOM_GYM_COMPLIANCE_KINDS (comma-separated; ctest runs one kind per case), else every
kind atomd's ListPredictors offers.
"""

import os

import pytest

from atom_gym.compliance import predictor_service as compliance


def kinds(address):
    given = [k for k in os.environ.get("ATOM_GYM_COMPLIANCE_KINDS", "").split(",") if k]
    if given:
        return given
    with compliance.Target(address, "") as target:
        return list(target.listed().kinds)


@pytest.mark.parametrize("check", compliance.CHECKS, ids=compliance.check_name)
def test_atomd_passes_the_compliance_suite(address, check):
    for kind in kinds(address):
        with compliance.Target(address, kind) as target:
            check(target)


def test_atomd_lists_its_kinds_with_their_capabilities(address):
    with compliance.Target(address, "") as target:
        listed = target.listed()
    infos = {info.kind: info for info in listed.predictors}
    assert list(infos) == list(listed.kinds) == ["atom", "game_static", "cv", "sf"]
    assert [(infos[k].has_theta, infos[k].adapts_theta, infos[k].robot_is_belief) for k in infos] == [
        (True, True, True), (True, False, True), (False, False, False), (False, False, False)]
    assert [infos[k].goal_driven for k in infos] == [True, True, False, True]
