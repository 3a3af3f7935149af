#!/usr/bin/python3
"""Writes the variants of deploy/k8s/ that deploy/image-check.sh runs with podman 4.3.

  kube_variant.py play --root R --run-id ID --host-port P --token-file F --out FILE
      The Deployment and the Service as they are, plus the token Secret they need, with only
      these changes: names carry the run id (so a user's own atomd pod is never touched),
      every object is labelled atom-gym-check=ID, and the container port gets hostIP 127.0.0.1
      and hostPort P. Without them `podman kube play` publishes the containerPort on every
      interface of the host (it has no --publish option in 4.3).
  kube_variant.py job --root R --env-file F --script-file S
      The sweep Job's pod for running one container per completion index (podman 4.3 cannot
      play kind Job): writes its env as podman --env-file lines to F
      and its shell script to S, and prints `completions N`, `user UID:GID`, `results PATH`,
      `tmp PATH` lines.
  kube_variant.py merge --results DIR --out FILE
      Merges DIR/seed<seed>/metrics.csv (one shard per seed, each over the same scenarios) into
      one file in atom-bench's own row order: scenario and predictor in the order the shards
      list them, then seed, then round.
"""

import argparse
import base64
import copy
import glob
import os
import sys

import yaml


def load(root, name):
    with open(os.path.join(root, "deploy", "k8s", name), encoding="utf-8") as f:
        return [d for d in yaml.safe_load_all(f) if d]


def play(args):
    (deployment,) = load(args.root, "atomd-deployment.yaml")
    (service,) = load(args.root, "atomd-service.yaml")
    suffix = f"check-{args.run_id}"
    label = {"atom-gym-check": args.run_id}
    token = open(args.token_file, "rb").read().strip() + b"\n"

    deployment = copy.deepcopy(deployment)
    deployment["metadata"]["name"] = f"atomd-{suffix}"
    deployment["metadata"].setdefault("labels", {}).update(label)
    pod = deployment["spec"]["template"]
    pod["metadata"].setdefault("labels", {}).update(label)
    (container,) = pod["spec"]["containers"]
    for port in container["ports"]:
        if port["containerPort"] == 50051:
            port["hostIP"] = "127.0.0.1"
            port["hostPort"] = args.host_port
    secrets = {}
    for volume in pod["spec"].get("volumes", []):
        if "secret" in volume:
            old = volume["secret"]["secretName"]
            secrets[old] = volume["secret"]["secretName"] = f"{old}-{suffix}"
    if "atomd-token" not in secrets:
        sys.exit("kube_variant: the Deployment mounts no Secret atomd-token")

    service = copy.deepcopy(service)
    service["metadata"]["name"] = f"atomd-{suffix}"
    service["metadata"].setdefault("labels", {}).update(label)

    secret = {
        "apiVersion": "v1",
        "kind": "Secret",
        "metadata": {"name": secrets["atomd-token"], "namespace": deployment["metadata"]["namespace"],
                     "labels": label},
        "type": "Opaque",
        "data": {"token": base64.b64encode(token).decode()},
    }
    with open(args.out, "w", encoding="utf-8") as f:
        yaml.safe_dump_all([secret, deployment, service], f, sort_keys=False)
    print(secrets["atomd-token"])


def job(args):
    (job_doc,) = [d for d in load(args.root, "bench-sweep-job.yaml") if d["kind"] == "Job"]
    pod = job_doc["spec"]["template"]["spec"]
    (container,) = pod["containers"]
    if container["command"] != ["/bin/sh", "-c"] or len(container["args"]) != 1:
        sys.exit("kube_variant: the Job's container is not /bin/sh -c SCRIPT")
    env = {e["name"]: e["value"] for e in container.get("env", [])}
    with open(args.env_file, "w", encoding="utf-8") as f:
        f.writelines(f"{k}={v}\n" for k, v in env.items())
    with open(args.script_file, "w", encoding="utf-8") as f:
        f.write(container["args"][0])
    mounts = {m["name"]: m["mountPath"] for m in container.get("volumeMounts", [])}
    print("completions", int(env["SEEDS"]))
    print("user", f'{pod["securityContext"]["runAsUser"]}:{pod["securityContext"]["runAsGroup"]}')
    print("results", mounts["results"])
    print("tmp", mounts["tmp"])


def merge(args):
    header, rows, scenarios, predictors = None, [], [], []
    shards = sorted(glob.glob(os.path.join(args.results, "seed*", "metrics.csv")))
    if not shards:
        sys.exit(f"kube_variant: no seed*/metrics.csv in {args.results}")
    for path in shards:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines(keepends=True)
        if header is None:
            header = lines[0]
        elif lines[0] != header:
            sys.exit(f"kube_variant: {path}: another header")
        for i, line in enumerate(lines[1:]):
            scenario, predictor, _, seed = line.split(",")[:4]
            for name, seen in ((scenario, scenarios), (predictor, predictors)):
                if name not in seen:
                    seen.append(name)
            rows.append(((scenarios.index(scenario), predictors.index(predictor), int(seed), i), line))
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(header + "".join(line for _, line in sorted(rows)))
    print(f"{len(rows)} rows from {len(shards)} shards")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("play")
    p.add_argument("--root", required=True)
    p.add_argument("--run-id", required=True)
    p.add_argument("--host-port", type=int, required=True)
    p.add_argument("--token-file", required=True)
    p.add_argument("--out", required=True)
    p = sub.add_parser("job")
    p.add_argument("--root", required=True)
    p.add_argument("--env-file", required=True)
    p.add_argument("--script-file", required=True)
    p = sub.add_parser("merge")
    p.add_argument("--results", required=True)
    p.add_argument("--out", required=True)
    args = parser.parse_args()
    {"play": play, "job": job, "merge": merge}[args.command](args)


if __name__ == "__main__":
    main()
