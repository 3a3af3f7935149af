"""python3 -m atom_gym.compliance --server HOST:PORT --predictor KIND: the PredictorService checks.

Prints one line per check (PASS/FAIL, seconds, and what broke the contract) and exits with status
0 if every check passed, 1 if one failed, 2 on bad arguments or an endpoint that does not answer
ListPredictors at all.
"""

import argparse
import sys

import grpc

from atom_gym.compliance import predictor_service


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m atom_gym.compliance", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", required=True, help="the PredictorService endpoint, HOST:PORT")
    parser.add_argument("--predictor", action="append", default=[],
                        help="predictor kind to test (repeatable); default: every kind the endpoint lists")
    parser.add_argument("--check", action="append", default=[],
                        help="run only this check (repeatable; names: "
                        + ", ".join(predictor_service.check_name(c) for c in predictor_service.CHECKS) + ")")
    parser.add_argument("--auth-token-file", help="file holding the bearer token the endpoint requires")
    parser.add_argument("--tls-ca", help="PEM CA file: connect with TLS and verify the endpoint with it")
    parser.add_argument("--timeout", type=float, default=30.0, help="deadline of each call, s (default %(default)s)")
    args = parser.parse_args(argv)
    by_name = {predictor_service.check_name(c): c for c in predictor_service.CHECKS}
    unknown = [name for name in args.check if name not in by_name]
    if unknown:
        parser.error(f"--check: unknown {', '.join(unknown)}")
    if not args.timeout > 0:
        parser.error("--timeout must be > 0")
    token = open(args.auth_token_file).read().strip() if args.auth_token_file else None
    tls_ca = open(args.tls_ca, "rb").read() if args.tls_ca else None
    kinds = args.predictor
    if not kinds:
        with predictor_service.Target(args.server, "", token=token, tls_ca=tls_ca, timeout=args.timeout) as target:
            try:
                kinds = list(target.listed().kinds)
            except grpc.RpcError as e:
                print(f"compliance: {args.server}: ListPredictors failed: {e.code().name}: {e.details()}",
                      file=sys.stderr)
                return 2
    failed = 0
    for kind in kinds:
        def report(name, error, seconds, kind=kind):
            print(f"{'PASS' if error is None else 'FAIL'} {kind} {name} ({seconds:.2f} s)"
                  + ("" if error is None else f": {error}"), flush=True)

        results = predictor_service.run(args.server, kind, token=token, tls_ca=tls_ca, timeout=args.timeout,
                                        checks=[by_name[n] for n in args.check] or None, report=report)
        failed += sum(error is not None for _, error, _ in results)
    print(f"{failed} check(s) failed" if failed else "all checks passed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
