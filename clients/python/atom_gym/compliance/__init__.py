"""Compliance suites: contract checks any endpoint of an AToM Gym service can be run against.

    /usr/bin/python3 -m atom_gym.compliance --server HOST:PORT --predictor KIND

runs every check of :mod:`atom_gym.compliance.predictor_service` against a PredictorService
(atomd's, or an external one such as clients/python/examples/external_predictor.py) for one
predictor kind, printing one line per check; exit status 0 if all pass. From pytest::

    from atom_gym.compliance import predictor_service as compliance

    @pytest.mark.parametrize("check", compliance.CHECKS, ids=compliance.check_name)
    def test_contract(check):
        with compliance.Target("127.0.0.1:50061", "kalman_cv") as target:
            check(target)
"""
