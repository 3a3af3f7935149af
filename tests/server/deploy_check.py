#!/usr/bin/env python3
"""Checks what can be checked of deploy/ without a Docker engine or a cluster.

- deploy/Dockerfile builds the way ./run does: it runs deploy/install-deps.sh itself (so the
  package list is the same), then `cmake --preset release` and `cmake --build --preset release`;
  it copies every source folder the top-level CMakeLists.txt needs; its runtime stage installs
  a package for every shared library of the binaries it ships (ldd + dpkg on this machine);
  non-root user, atomd --listen 0.0.0.0:50051 entrypoint, gRPC-health HEALTHCHECK.
- deploy/compose.yaml and deploy/k8s/*.yaml parse (python3-yaml) and are consistent: health
  checks through atom-health / native gRPC probes, resource requests, the Service selects the
  Deployment, the Deployment reads its bearer token from a mounted Secret, the Indexed Job's shell script (run here with /bin/sh for every completion index)
  covers every scenario × seed exactly once.

Usage: deploy_check.py --root REPO [--binaries atomd atom-health atom-bench]
"""
import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import unittest

import yaml

ARGS = None


def read(*parts):
    with open(os.path.join(ARGS.root, *parts), encoding="utf-8") as f:
        return f.read()


def dockerfile_instructions():
    """(instruction, argument) pairs with line continuations joined and comments dropped."""
    text = read("deploy", "Dockerfile")
    lines, current = [], ""
    for raw in text.splitlines():
        stripped = raw.strip()
        if not current and (not stripped or stripped.startswith("#")):
            continue
        if stripped.endswith("\\"):
            current += stripped[:-1] + " "
            continue
        current += stripped
        lines.append(current)
        current = ""
    out = []
    for line in lines:
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    return out


def run_script_build_commands():
    """The commands of ./run's build() function, in order."""
    text = read("run")
    body = re.search(r"^build\(\) \{\n(.*?)^\}", text, re.S | re.M)
    assert body, "./run has no build() function"
    commands = []
    for line in body.group(1).splitlines():
        line = line.strip()
        for command in ("deploy/install-deps.sh", "cmake --preset release", "cmake --build --preset release"):
            if command in line:
                commands.append(command)
    return commands


class DockerfileTest(unittest.TestCase):
    def setUp(self):
        self.ins = dockerfile_instructions()
        self.runs = " && ".join(arg for word, arg in self.ins if word == "RUN")

    def test_multi_stage_debian_12(self):
        froms = [arg for word, arg in self.ins if word == "FROM"]
        self.assertGreaterEqual(len(froms), 2)
        for f in froms:
            self.assertRegex(f, r"^debian:12(-slim)?\b", f)
        self.assertIn("AS build", froms[0])

    def test_builds_exactly_like_run(self):
        commands = run_script_build_commands()
        self.assertEqual(commands, ["deploy/install-deps.sh", "cmake --preset release", "cmake --build --preset release"])
        positions = [self.runs.find(c) for c in commands]
        self.assertNotIn(-1, positions, f"Dockerfile RUN lines lack one of {commands}")
        self.assertEqual(positions, sorted(positions), "same order as ./run")
        copies = [arg for word, arg in self.ins if word == "COPY"]
        self.assertTrue(any(c.startswith("deploy/install-deps.sh") for c in copies))
        # No package list of its own in the build stage: the script is the single source.
        build_stage = self.ins[: [i for i, (w, _) in enumerate(self.ins) if w == "FROM"][1]]
        self.assertFalse(any("apt-get install" in arg for w, arg in build_stage if w == "RUN"))

    def test_copies_every_source_folder_the_build_needs(self):
        copied = set()
        for word, arg in self.ins:
            if word == "COPY" and not arg.startswith("--from"):
                parts = arg.split()
                copied.update(p.rstrip("/") for p in parts[:-1])
        for path in copied:
            self.assertTrue(os.path.exists(os.path.join(ARGS.root, path)), f"COPY {path}: no such path")
        top = read("CMakeLists.txt")
        for folder in re.findall(r"add_subdirectory\((\w+)\)", top):
            self.assertIn(folder, copied, f"the top-level CMakeLists.txt needs {folder}/")
        for f in ("CMakeLists.txt", "CMakePresets.json"):
            self.assertTrue(any(f in arg.split() for w, arg in self.ins if w == "COPY"), f)

    def test_runtime_stage(self):
        users = [arg for word, arg in self.ins if word == "USER"]
        self.assertTrue(users)
        self.assertNotIn(users[-1].split(":")[0], ("0", "root"))
        entry = [arg for word, arg in self.ins if word == "ENTRYPOINT"]
        self.assertEqual(json.loads(entry[-1]), ["atomd", "--listen", "0.0.0.0:50051"])
        health = [arg for word, arg in self.ins if word == "HEALTHCHECK"]
        self.assertTrue(health and "atom-health" in health[-1] and "50051" in health[-1])
        self.assertIn("50051", [arg for word, arg in self.ins if word == "EXPOSE"])
        shipped = " ".join(arg for word, arg in self.ins if word == "COPY" and arg.startswith("--from=build"))
        for binary in ("atomd", "atom-health", "atom-bench"):
            self.assertIn(f"/src/build/release/bin/{binary}", shipped)

    def test_runtime_packages_cover_the_shared_libraries(self):
        if not ARGS.binaries:
            self.skipTest("no binaries given")
        runtime_start = [i for i, (w, _) in enumerate(self.ins) if w == "FROM"][-1]
        runtime_runs = " ".join(arg for w, arg in self.ins[runtime_start:] if w == "RUN")
        listed = set(re.findall(r"\b(lib[\w.+-]+|zlib1g)\b", runtime_runs))
        base_image = {"libc6", "libgcc-s1"}
        needed = {}  # library path -> binaries
        for binary in ARGS.binaries:
            ldd = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
            for lib in re.findall(r"=> (/\S+)", ldd):
                needed.setdefault(lib, []).append(os.path.basename(binary))
        owners = owners_of(needed)
        missing = {}
        for lib, binaries in needed.items():
            package = owners.get(lib)
            if package and package not in listed | base_image:
                missing.setdefault(package, []).append(f"{lib} ({', '.join(binaries)})")
        self.assertEqual(missing, {}, "add these packages to the Dockerfile's runtime stage")


def owners_of(paths):
    """Library path -> owning Debian package (merged-/usr aware), with one dpkg call."""
    variants = {}
    for path in paths:
        forms = {path, os.path.realpath(path)}
        forms |= {f[len("/usr"):] for f in forms if f.startswith("/usr/")}
        forms |= {"/usr" + f for f in list(forms) if not f.startswith("/usr/")}
        for f in forms:
            variants.setdefault(f, set()).add(path)
    out = subprocess.run(["dpkg", "-S"] + sorted(variants), capture_output=True, text=True).stdout
    owners = {}
    for line in out.splitlines():
        package, _, file = line.partition(": ")
        for path in variants.get(file.strip(), ()):
            owners.setdefault(path, package.split(":")[0].strip())
    return owners


class InstallDepsTest(unittest.TestCase):
    def test_lists_what_this_check_uses(self):
        text = read("deploy", "install-deps.sh")
        for package in ("python3", "python3-yaml", "openssl"):
            self.assertRegex(text, rf"\b{re.escape(package)}\b")


class ComposeTest(unittest.TestCase):
    def setUp(self):
        self.doc = yaml.safe_load(read("deploy", "compose.yaml"))

    def test_server_and_benchmark(self):
        services = self.doc["services"]
        atomd, bench = services["atomd"], services["bench"]
        for service in (atomd, bench):
            build = service["build"]
            context = os.path.normpath(os.path.join(ARGS.root, "deploy", build["context"]))
            self.assertTrue(os.path.exists(os.path.join(context, build["dockerfile"])))
            self.assertTrue(os.path.exists(os.path.join(context, "CMakeLists.txt")))
        self.assertIn("atom-health", " ".join(atomd["healthcheck"]["test"]))
        self.assertEqual(bench["depends_on"]["atomd"]["condition"], "service_healthy")
        command = bench["command"]
        self.assertEqual(bench["entrypoint"], ["atom-bench"])
        self.assertEqual(command[command.index("--server") + 1], "atomd:50051")
        self.assertTrue(any(v.endswith(":/out") for v in bench["volumes"]))
        self.assertIn("127.0.0.1:50051:50051", atomd["ports"])


def k8s_documents():
    docs = []
    folder = os.path.join(ARGS.root, "deploy", "k8s")
    for name in sorted(os.listdir(folder)):
        if name.endswith(".yaml"):
            with open(os.path.join(folder, name), encoding="utf-8") as f:
                docs += [d for d in yaml.safe_load_all(f) if d]
    return docs


class KubernetesTest(unittest.TestCase):
    def setUp(self):
        self.docs = k8s_documents()
        self.by_kind = {}
        for d in self.docs:
            self.by_kind.setdefault(d["kind"], []).append(d)

    def test_one_namespace(self):
        namespaces = {d["metadata"]["name"] for d in self.by_kind["Namespace"]}
        for d in self.docs:
            if d["kind"] != "Namespace":
                self.assertIn(d["metadata"]["namespace"], namespaces, d["metadata"]["name"])

    def test_deployment_probes_and_resources(self):
        (deployment,) = self.by_kind["Deployment"]
        pod = deployment["spec"]["template"]["spec"]
        (container,) = pod["containers"]
        self.assertEqual(container["readinessProbe"]["grpc"]["port"], 50051)
        self.assertEqual(container["livenessProbe"]["grpc"]["port"], 50051)
        self.assertIn("cpu", container["resources"]["requests"])
        self.assertIn("memory", container["resources"]["requests"])
        self.assertIn(50051, [p["containerPort"] for p in container["ports"]])
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])
        grace = [a for a in container["args"] if a.startswith("--shutdown-grace=")]
        self.assertTrue(grace)
        self.assertGreater(pod["terminationGracePeriodSeconds"], int(grace[0].split("=")[1]))
        labels = deployment["spec"]["template"]["metadata"]["labels"]
        (service,) = self.by_kind["Service"]
        for k, v in service["spec"]["selector"].items():
            self.assertEqual(labels.get(k), v)
        (port,) = service["spec"]["ports"]
        self.assertEqual(port["port"], 50051)
        self.assertIn(port["targetPort"], [p.get("name") for p in container["ports"]] + [50051])

    def test_deployment_requires_the_token_secret(self):
        (deployment,) = self.by_kind["Deployment"]
        pod = deployment["spec"]["template"]["spec"]
        (container,) = pod["containers"]
        token = [a.split("=", 1)[1] for a in container["args"] if a.startswith("--auth-token-file=")]
        self.assertTrue(token, "the Deployment serves without --auth-token-file")
        secrets = {v["name"]: v["secret"] for v in pod["volumes"] if "secret" in v}
        mounts = [m for m in container["volumeMounts"] if m["name"] in secrets]
        self.assertTrue(any(token[0].startswith(m["mountPath"].rstrip("/") + "/") for m in mounts),
                        f"{token[0]} is not in a mounted Secret")
        for secret in secrets.values():
            self.assertIn("optional", secret, "podman 4.3's kube play crashes on a secret volume without it")
        # The files are group-readable for fsGroup, atomd's group.
        self.assertEqual(pod["securityContext"].get("fsGroup"), pod["securityContext"]["runAsGroup"])

    def test_indexed_job_shards_one_pod_per_seed(self):
        (job,) = self.by_kind["Job"]
        spec = job["spec"]
        self.assertEqual(spec["completionMode"], "Indexed")
        pod = spec["template"]["spec"]
        (container,) = pod["containers"]
        env = {e["name"]: e["value"] for e in container["env"]}
        # The scenarios come from the image's atom-bench ("all"), not from a list in the Job.
        self.assertEqual(env["SCENARIO"], "all")
        seeds = int(env["SEEDS"])
        self.assertEqual(spec["completions"], seeds)
        self.assertLessEqual(spec["parallelism"], spec["completions"])
        self.assertIn("cpu", container["resources"]["requests"])
        claims = {d["metadata"]["name"] for d in self.by_kind["PersistentVolumeClaim"]}
        for volume in pod["volumes"]:
            if "persistentVolumeClaim" in volume:
                self.assertIn(volume["persistentVolumeClaim"]["claimName"], claims)
        # Run the pod's script for every index with atom-bench replaced by echo.
        script = container["args"][0].replace("exec atom-bench", "echo atom-bench")
        self.assertEqual(container["command"], ["/bin/sh", "-c"])
        runs = []
        for i in range(spec["completions"]):
            out = subprocess.run(["/bin/sh", "-c", script], capture_output=True, text=True, check=True,
                                 env={**env, "JOB_COMPLETION_INDEX": str(i), "PATH": os.environ["PATH"]}).stdout
            line = [l for l in out.splitlines() if l.startswith("atom-bench")][0]
            argv = shlex.split(line)
            runs.append((argv[argv.index("--scenario") + 1], int(argv[argv.index("--seed") + 1]),
                         argv[argv.index("--seeds") + 1], argv[argv.index("--out") + 1]))
        first = int(env["FIRST_SEED"])
        expected = [("all", first + k, "1", f"/results/seed{first + k}") for k in range(seeds)]
        self.assertEqual(runs, expected)

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--root", required=True)
    parser.add_argument("--binaries", nargs="*", default=[])
    ARGS, rest = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
