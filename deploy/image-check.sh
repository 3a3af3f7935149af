#!/usr/bin/env bash
# Runs the container image atom-gym:latest (made by deploy/image.sh) for real with podman and
# drives it from this machine, through 127.0.0.1 only:
#
#   0. contents: no compilers, sources, test binaries or -dev packages in the runtime image
#   1. start as the unprivileged user, port on 127.0.0.1, until its own HEALTHCHECK is healthy
#   2. atom-bench --server on exchange with all predictors: metrics.csv byte-identical to the
#      in-process run; the Python client's random agent
#   3. token + TLS mounted into the container: no token → UNAUTHENTICATED, token → OK
#   4. podman stop (SIGTERM) while a client streams steps: exit 0 within the grace period,
#      every streamed response complete
#   5. podman kube play of the Deployment + Service (+ the token Secret); the sweep Job, which
#      podman 4.3 cannot play, as one container per completion index, merged vs one run
#   6. podman-compose up -d / down with deploy/compose.yaml: health and one call
#   7. cleanup of everything this run started (label atom-gym-check=<run id>), also on failure
#
#   deploy/image-check.sh      (./run image-check; needs ./run image and the host build)
#
# Artefacts (bench outputs, logs, generated manifests) go to build/image-check/<run id>/.
# Podman runs with deploy/podman/containers.conf through CONTAINERS_CONF (runc, ulimits).
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."
root=$PWD

export CONTAINERS_CONF=${CONTAINERS_CONF:-$root/deploy/podman/containers.conf}
export ATOM_GYM_PROTO_DIR=$root/build/release/python
image=${ATOM_IMAGE:-atom-gym:latest}
bin=$root/build/release/bin
py=/usr/bin/python3
run_id=$(date -u +%Y%m%d-%H%M%S)-$$
label="atom-gym-check=$run_id"
work=$root/build/image-check/$run_id
grace=10  # atomd --shutdown-grace in steps 4-6 (s)

log() { echo "image-check: $*"; }
fail() { echo "image-check: FAILED: $*" >&2; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
free_port() { "$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

[[ $(id -u) -eq 0 ]] || fail "run as root (the image is in podman's root storage)"
command -v podman >/dev/null || fail "podman is not installed: run ./run image first"
podman image exists "$image" || fail "no image $image: run ./run image first"
for b in atom-bench atom-health; do
  [[ -x "$bin/$b" ]] || fail "$bin/$b missing: build the host tree first (./run test)"
done
[[ -f "$ATOM_GYM_PROTO_DIR/atom/v1/env_pb2.py" ]] || fail "no Python stubs in $ATOM_GYM_PROTO_DIR: build the host tree first"
rm -rf "$root/build/image-check"
mkdir -p "$work"
# podman's own messages; without systemd it logs "unable to get systemd connection" for every
# container with a health check, which is expected here.
podman_log=$work/podman.log

# --- cleanup: only what this run created ------------------------------------------------
kube_files=()
kube_secret=""
kube_network_existed=yes
podman network exists podman-default-kube-network || kube_network_existed=no
compose_project=""
compose_file=""
cleanup() {
  local rc=$? ids
  set +e
  if [[ -n "$compose_file" ]]; then
    podman-compose -p "$compose_project" -f "$compose_file" down -v >"$work/compose-down.log" 2>&1
    ids=$(podman ps -a -q --filter "label=io.podman.compose.project=$compose_project")
    [[ -n "$ids" ]] && podman rm -f -t 0 $ids >/dev/null 2>>"$podman_log"
    ids=$(podman volume ls -q --filter "label=io.podman.compose.project=$compose_project")
    [[ -n "$ids" ]] && podman volume rm -f $ids >/dev/null
    podman pod exists "pod_$compose_project" && podman pod rm -f "pod_$compose_project" >/dev/null
    ids=$(podman network ls -q --filter "label=io.podman.compose.project=$compose_project")
    [[ -n "$ids" ]] && podman network rm -f $ids >/dev/null
  fi
  for f in "${kube_files[@]}"; do podman kube down "$f" >/dev/null 2>&1; done
  ids=$(podman pod ps -q --filter "label=$label")
  [[ -n "$ids" ]] && podman pod rm -f $ids >/dev/null 2>>"$podman_log"
  ids=$(podman ps -a -q --filter "label=$label")
  [[ -n "$ids" ]] && podman rm -f -t 0 $ids >/dev/null 2>>"$podman_log"
  ids=$(podman volume ls -q --filter "label=$label")
  [[ -n "$ids" ]] && podman volume rm -f $ids >/dev/null
  # kube play keeps a Secret as a podman secret and, for the secret volume, a named volume of
  # the same name; neither carries our label, both carry the run id in their name.
  if [[ -n "$kube_secret" ]]; then
    podman secret rm "$kube_secret" >/dev/null 2>&1
    podman volume rm -f "$kube_secret" >/dev/null 2>&1
  fi
  # kube play makes podman's default kube network on first use; remove it only if this run did.
  if [[ "$kube_network_existed" == no ]] && podman network exists podman-default-kube-network; then
    podman network rm podman-default-kube-network >/dev/null 2>&1
  fi
  local left
  left=$(podman ps -a -q --filter "label=$label"; podman pod ps -q --filter "label=$label"; podman volume ls -q --filter "label=$label")
  if [[ -n "$left" ]]; then
    echo "image-check: cleanup left these behind: $left" >&2
    [[ $rc -eq 0 ]] && rc=1
  else
    log "[7/7] cleanup: PASS — removed the containers, pods, volumes, networks and secret of run $run_id"
  fi
  if [[ $rc -eq 0 ]]; then
    log "PASSED in $((SECONDS - check_start)) s (artefacts in ${work#$root/})"
  else
    echo "image-check: FAILED (exit $rc); artefacts and logs in ${work#$root/}" >&2
  fi
  exit $rc
}
check_start=$SECONDS
trap cleanup EXIT

# Waits until the container's own health check passes (runs it with `podman healthcheck run`:
# there is no systemd here to run podman's health-check timers). Prints the seconds since t0
# (default: now).
wait_healthy() {  # container timeout-seconds [t0]
  local name=$1 timeout=$2 t0=${3:-$(now)} state
  while true; do
    if podman healthcheck run "$name" >/dev/null 2>&1; then
      break
    fi
    state=$(podman inspect --format '{{.State.Status}}' "$name" 2>/dev/null || echo gone)
    if [[ "$state" != running ]]; then
      podman logs "$name" >&2 2>&1 || true
      fail "container $name is $state before it became healthy"
    fi
    if [[ $(elapsed "$t0" "$(now)" | cut -d. -f1) -ge $timeout ]]; then
      podman logs "$name" >&2 2>&1 || true
      fail "container $name not healthy after $timeout s"
    fi
    sleep 0.1
  done
  state=$(podman inspect --format '{{.State.Healthcheck.Status}}' "$name")
  [[ "$state" == healthy ]] || fail "container $name: health status '$state' after a passing check"
  elapsed "$t0" "$(now)"
}

run_args=(--label "$label" --security-opt no-new-privileges --cap-drop ALL)

# --- 0. contents ------------------------------------------------------------------------
t=$SECONDS
podman run --rm "${run_args[@]}" --user 0 --entrypoint /bin/sh "$image" -c '
  set -e
  for tool in cc gcc g++ c++ clang cmake ninja make ld as cc1plus protoc; do
    if command -v "$tool" >/dev/null; then echo "compiler/build tool: $(command -v "$tool")"; fi
  done
  for d in /src /usr/include/c++ /usr/lib/gcc; do [ ! -e "$d" ] || echo "build tree or headers: $d"; done
  find / -xdev \( -name "*_test" -o -name "*_tests" -o -name "*.o" -o -name "*.a" -o -name CMakeCache.txt \) -print | sed "s/^/test binary or build file: /"
  dpkg-query -W -f "\${Package}\n" | grep -E -- "-dev$" | sed "s/^/development package: /" || true
  ls /usr/local/bin | tr "\n" " " | sed "s/^/binaries: /"; echo
' >"$work/contents.txt" 2>>"$podman_log" || fail "could not inspect the image's contents: $(tail -n 3 "$podman_log")"
grep -v '^binaries: ' "$work/contents.txt" && fail "[0/7] the runtime image carries build files (above)"
grep -qx 'binaries: atom-bench atom-health atomd ' "$work/contents.txt" \
  || fail "[0/7] /usr/local/bin is not exactly atom-bench atom-health atomd: $(cat "$work/contents.txt")"
size=$(podman image inspect --format '{{.Size}}' "$image")
log "[0/7] contents: PASS — no compilers, sources, test binaries or -dev packages; image $(numfmt --to=si "$size")B ($((SECONDS - t)) s)"

# --- 1. start, healthy --------------------------------------------------------------------
t=$SECONDS
# The in-process reference of step 2 runs meanwhile (it only needs the host build).
bench_args=(--scenario exchange --predictors atom,game_static,cv,sf --no-plots)
"$bin/atom-bench" "${bench_args[@]}" --out "$work/bench-local" >"$work/bench-local.log" 2>&1 &
local_bench=$!
port=$(free_port)
serve=atom-check-$run_id-serve
t0=$(now)
podman run -d --name "$serve" "${run_args[@]}" -p "127.0.0.1:$port:50051" "$image" \
  --workers 2 --shutdown-grace "$grace" >/dev/null 2>>"$podman_log" || fail "[1/7] podman run $image failed: $(tail -n 3 "$podman_log")"
cold=$(wait_healthy "$serve" 60 "$t0")
uid=$(podman exec "$serve" awk '/^Uid:/ { print $2 }' /proc/1/status)
[[ "$uid" == 10001 ]] || fail "[1/7] atomd runs as uid $uid, not 10001"
published=$(podman port "$serve" 50051/tcp)
[[ "$published" == "127.0.0.1:$port" ]] || fail "[1/7] port published as '$published', expected 127.0.0.1:$port only"
# Into a file first: `podman logs | grep -q` fails under pipefail when grep stops reading early.
# The line may follow the first passing health check by a moment.
for _ in $(seq 50); do
  podman logs "$serve" >"$work/serve-start.log" 2>&1
  grep -qx 'atomd listening on 0.0.0.0:50051' "$work/serve-start.log" && break
  sleep 0.1
done
grep -qx 'atomd listening on 0.0.0.0:50051' "$work/serve-start.log" \
  || fail "[1/7] no 'atomd listening on 0.0.0.0:50051' line in the container's log (${work#$root/}/serve-start.log)"
log "[1/7] start: PASS — healthy ${cold} s after podman run (HEALTHCHECK atom-health), uid 10001, published on 127.0.0.1:$port only ($((SECONDS - t)) s)"

# --- 2. atom-bench --server and the random agent --------------------------------------------
t=$SECONDS
"$bin/atom-bench" "${bench_args[@]}" --server "127.0.0.1:$port" --out "$work/bench-server" >"$work/bench-server.log" 2>&1 \
  || fail "[2/7] atom-bench --server 127.0.0.1:$port failed (see ${work#$root/}/bench-server.log)"
wait "$local_bench" || fail "[2/7] the in-process atom-bench failed (see ${work#$root/}/bench-local.log)"
cmp "$work/bench-local/metrics.csv" "$work/bench-server/metrics.csv" \
  || fail "[2/7] metrics.csv through the container differs from the in-process run"
rows=$(($(wc -l <"$work/bench-local/metrics.csv") - 1))
"$py" clients/python/examples/random_agent.py --address "127.0.0.1:$port" --scenario exchange --episodes 2 \
  >"$work/random-agent.log" 2>&1 || fail "[2/7] random_agent.py failed: $(tail -n 3 "$work/random-agent.log")"
grep -q '^episode 1 ' "$work/random-agent.log" || fail "[2/7] random_agent.py did not finish 2 episodes"
log "[2/7] clients: PASS — atom-bench --server metrics.csv ($rows rows, exchange × atom,game_static,cv,sf) byte-identical to in-process; random_agent.py 2 episodes ($((SECONDS - t)) s)"

# --- 3. token and TLS -----------------------------------------------------------------------
t=$SECONDS
secrets=$work/secrets
mkdir -p "$secrets"
openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=atom-gym check CA" \
  -keyout "$work/ca.key" -out "$secrets/ca.crt" 2>/dev/null
openssl req -newkey rsa:2048 -nodes -subj "/CN=localhost" -keyout "$secrets/tls.key" -out "$work/tls.csr" 2>/dev/null
printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\n' >"$work/san.ext"
openssl x509 -req -in "$work/tls.csr" -CA "$secrets/ca.crt" -CAkey "$work/ca.key" -CAcreateserial -days 2 \
  -extfile "$work/san.ext" -out "$secrets/tls.crt" 2>/dev/null
openssl rand -hex 32 >"$secrets/token"
echo wrong-token >"$work/wrong-token"
chown -R 10001:10001 "$secrets" && chmod 0500 "$secrets" && chmod 0400 "$secrets"/*
tls_port=$(free_port)
secure=atom-check-$run_id-tls
podman run -d --name "$secure" "${run_args[@]}" -p "127.0.0.1:$tls_port:50051" \
  -v "$secrets:/run/secrets/atomd:ro" \
  --health-cmd 'atom-health --address 127.0.0.1:50051 --timeout 3 --tls --ca /run/secrets/atomd/ca.crt --server-name localhost' \
  "$image" --auth-token-file /run/secrets/atomd/token \
  --tls-cert /run/secrets/atomd/tls.crt --tls-key /run/secrets/atomd/tls.key >/dev/null 2>>"$podman_log" \
  || fail "[3/7] podman run with token and TLS failed"
wait_healthy "$secure" 60 >/dev/null
tls=(--address "127.0.0.1:$tls_port" --ca "$secrets/ca.crt" --server-name localhost)
"$py" deploy/check_client.py call "${tls[@]}" --expect UNAUTHENTICATED >"$work/auth.log" 2>&1 \
  || fail "[3/7] a call without the token: $(tail -n 2 "$work/auth.log")"
"$py" deploy/check_client.py call "${tls[@]}" --token-file "$work/wrong-token" --expect UNAUTHENTICATED >>"$work/auth.log" 2>&1 \
  || fail "[3/7] a call with a wrong token: $(tail -n 2 "$work/auth.log")"
"$py" deploy/check_client.py call "${tls[@]}" --token-file "$secrets/token" --expect OK >>"$work/auth.log" 2>&1 \
  || fail "[3/7] a call with the token: $(tail -n 2 "$work/auth.log")"
"$py" deploy/check_client.py call --address "127.0.0.1:$tls_port" --timeout 5 --expect UNAVAILABLE >>"$work/auth.log" 2>&1 \
  || fail "[3/7] a plaintext call to the TLS port: $(tail -n 2 "$work/auth.log")"
podman rm -f -t 5 "$secure" >/dev/null 2>>"$podman_log"
log "[3/7] token + TLS: PASS — no token and a wrong token UNAUTHENTICATED, the token OK, plaintext refused ($((SECONDS - t)) s)"

# --- 4. SIGTERM while streaming -----------------------------------------------------------------
t=$SECONDS
rm -f "$work/stream.ready"
"$py" deploy/check_client.py stream --address "127.0.0.1:$port" --steps 150 --interval 0.2 \
  --ready-file "$work/stream.ready" >"$work/stream.log" 2>&1 &
client=$!
for _ in $(seq 300); do [[ -s "$work/stream.ready" ]] && break; sleep 0.1; done
[[ -s "$work/stream.ready" ]] || fail "[4/7] the streaming client got no first response: $(cat "$work/stream.log")"
sleep 0.5
t0=$(now)
podman stop -t $((grace + 10)) "$serve" >/dev/null 2>>"$podman_log" || fail "[4/7] podman stop $serve failed: $(tail -n 3 "$podman_log")"
stop_s=$(elapsed "$t0" "$(now)")
code=$(podman inspect --format '{{.State.ExitCode}}' "$serve")
wait "$client" || fail "[4/7] the streaming client saw a broken response: $(tail -n 2 "$work/stream.log")"
last=$(awk '/^stream:/ { print $NF }' "$work/stream.log")
[[ "$code" == 0 ]] || fail "[4/7] atomd exited $code after SIGTERM (expected 0)"
awk -v s="$stop_s" -v g="$grace" 'BEGIN { exit !(s <= g + 2) }' || fail "[4/7] podman stop took $stop_s s (grace $grace s)"
awk -v l="$last" -v t="$t0" 'BEGIN { exit !(l > t) }' || fail "[4/7] the stream ended before podman stop: no call was in flight"
podman logs "$serve" >"$work/serve.log" 2>&1
log "[4/7] SIGTERM: PASS — exit 0 in $stop_s s (grace $grace s); the in-flight stream finished ($(awk '/^stream:/ { print $2 }' "$work/stream.log") responses, all complete) ($((SECONDS - t)) s)"

# --- 5. podman kube play --------------------------------------------------------------------------
t=$SECONDS
kube_port=$(free_port)
kube=$work/kube-play.yaml
kube_secret=$("$py" deploy/kube_variant.py play --root "$root" --run-id "$run_id" --host-port "$kube_port" \
  --token-file "$secrets/token" --out "$kube") || fail "[5/7] could not write the kube play variant"
kube_files+=("$kube")
podman kube play "$kube" >"$work/kube-play.log" 2>&1 || fail "[5/7] podman kube play: $(tail -n 3 "$work/kube-play.log")"
pod=$(podman pod ps -q --filter "label=$label")
[[ -n "$pod" ]] || fail "[5/7] kube play started no pod labelled $label"
kube_ctr=$(podman ps -q --filter "pod=$pod" --filter "label=$label" --filter "ancestor=$image" | head -n 1)
[[ -z "$kube_ctr" ]] && kube_ctr=$(podman ps --filter "pod=$pod" --format '{{.ID}} {{.IsInfra}}' | awk '$2 == "false" { print $1; exit }')
[[ -n "$kube_ctr" ]] || fail "[5/7] no atomd container in pod $pod"
for _ in $(seq 300); do
  podman exec "$kube_ctr" atom-health --address 127.0.0.1:50051 --timeout 3 >/dev/null 2>&1 && break
  sleep 0.1
done
podman exec "$kube_ctr" atom-health --address 127.0.0.1:50051 --timeout 3 >/dev/null \
  || fail "[5/7] the kube play pod's atomd is not serving"
published=$(podman pod inspect --format '{{range $p, $b := .InfraConfig.PortBindings}}{{range $b}}{{.HostIP}}:{{.HostPort}} {{end}}{{end}}' "$pod")
[[ "$published" == "127.0.0.1:$kube_port " ]] || fail "[5/7] the pod publishes '$published', expected 127.0.0.1:$kube_port only"
"$py" deploy/check_client.py call --address "127.0.0.1:$kube_port" --expect UNAUTHENTICATED >"$work/kube-call.log" 2>&1 \
  || fail "[5/7] kube play pod without the token: $(tail -n 2 "$work/kube-call.log")"
# podman 4.3 writes a Secret's `data` value into the file without base64-decoding it; the
# client uses the token as the pod sees it, whichever way it was written.
podman exec "$kube_ctr" cat /run/secrets/atomd/token >"$work/kube-token" || fail "[5/7] the pod has no token file"
"$py" deploy/check_client.py call --address "127.0.0.1:$kube_port" --token-file "$work/kube-token" --expect OK >>"$work/kube-call.log" 2>&1 \
  || fail "[5/7] kube play pod with the token: $(tail -n 2 "$work/kube-call.log")"
podman kube down "$kube" >>"$work/kube-play.log" 2>&1 || fail "[5/7] podman kube down failed"
log "[5/7] kube play: PASS — Deployment + Service + token Secret served on 127.0.0.1:$kube_port only, token enforced ($((SECONDS - t)) s)"

# The sweep Job. podman 4.3 plays Pod, Deployment, PersistentVolumeClaim, ConfigMap and Secret,
# not Job, so its pod runs here once per completion index instead: the Job's script and env
# as they are, its user, read-only root and mounts (a host folder for the claim, a tmpfs for
# the emptyDir). The shards' metrics.csv, merged, must equal one unsharded atom-bench run's.
t=$SECONDS
if podman kube play --start=false deploy/k8s/bench-sweep-job.yaml >"$work/job-play.log" 2>&1; then
  podman kube down deploy/k8s/bench-sweep-job.yaml >/dev/null 2>&1 || true
  job_note="this podman played kind Job; the sweep still ran as one container per index"
else
  job_note="podman $(podman version --format '{{.Client.Version}}') cannot play kind Job ('$(tail -n 1 "$work/job-play.log")'), so one container per index"
fi
"$py" deploy/kube_variant.py job --root "$root" --env-file "$work/job.env" --script-file "$work/job.sh" \
  >"$work/job.txt" || fail "[5/7] could not read the sweep Job"
field() { awk -v k="$1" '$1 == k { print $2 }' "$work/job.txt"; }
job_env() { sed -n "s/^$1=//p" "$work/job.env"; }
completions=$(field completions)
results=$work/sweep-results
mkdir -p "$results" && chown 10001:10001 "$results"  # the claim, writable for fsGroup 10001
job_run=(--label "$label" --security-opt no-new-privileges --cap-drop ALL --user "$(field user)" --read-only
         --tmpfs "$(field tmp)" -v "$results:$(field results)" --env-file "$work/job.env" --entrypoint /bin/sh)
for ((i = 0; i < completions; i++)); do
  podman run --name "atom-check-$run_id-shard-$i" "${job_run[@]}" -e "JOB_COMPLETION_INDEX=$i" \
    "$image" -c "$(cat "$work/job.sh")" >"$work/shard-$i.log" 2>&1 \
    || fail "[5/7] sweep shard $i failed: $(tail -n 3 "$work/shard-$i.log")"
done
podman run --name "atom-check-$run_id-unsharded" "${job_run[@]}" "$image" -c \
  "exec atom-bench --scenario $(job_env SCENARIO) --seed $(job_env FIRST_SEED) --seeds $(job_env SEEDS) --jobs 2 --no-plots --out $(field results)/unsharded $(job_env EXTRA_ARGS)" \
  >"$work/unsharded.log" 2>&1 || fail "[5/7] the unsharded sweep failed: $(tail -n 3 "$work/unsharded.log")"
"$py" deploy/kube_variant.py merge --results "$results" --out "$work/merged-metrics.csv" >"$work/merge.log" \
  || fail "[5/7] could not merge the shards' metrics.csv"
cmp "$work/merged-metrics.csv" "$results/unsharded/metrics.csv" \
  || fail "[5/7] the shards' merged metrics.csv differs from the unsharded run's"
log "[5/7] sweep Job: PASS — $completions shards ($(cat "$work/merge.log")) merge into the unsharded run's metrics.csv byte for byte; $job_note ($((SECONDS - t)) s)"

# --- 6. podman-compose ----------------------------------------------------------------------------
t=$SECONDS
compose_port=$(free_port)
compose_project=atom-gym-check-$run_id
compose_file=$work/compose.yaml
"$py" - "$root/deploy/compose.yaml" "$compose_file" "$compose_port" "$root" <<'EOF' || fail "[6/7] could not write the compose variant"
# deploy/compose.yaml with the host port moved to a free one and the build context absolute.
import sys, yaml
src, dst, port, root = sys.argv[1:]
doc = yaml.safe_load(open(src))
doc.pop("name", None)
for service in doc["services"].values():
    service["build"]["context"] = root
    if "ports" in service:
        service["ports"] = [p.replace("127.0.0.1:50051:", f"127.0.0.1:{port}:") for p in service["ports"]]
yaml.safe_dump(doc, open(dst, "w"), sort_keys=False)
EOF
t0=$(now)
podman-compose -p "$compose_project" -f "$compose_file" up -d atomd >"$work/compose-up.log" 2>&1 \
  || fail "[6/7] podman-compose up -d: $(tail -n 3 "$work/compose-up.log")"
compose_ctr=$(podman ps -q --filter "label=io.podman.compose.project=$compose_project" --filter "label=com.docker.compose.service=atomd")
[[ -n "$compose_ctr" ]] || fail "[6/7] podman-compose started no atomd container"
compose_cold=$(wait_healthy "$compose_ctr" 60 "$t0")
published=$(podman port "$compose_ctr" 50051/tcp)
[[ "$published" == "127.0.0.1:$compose_port" ]] || fail "[6/7] compose publishes '$published', expected 127.0.0.1:$compose_port"
"$py" deploy/check_client.py call --address "127.0.0.1:$compose_port" --expect OK >"$work/compose-call.log" 2>&1 \
  || fail "[6/7] a call to the compose service: $(tail -n 2 "$work/compose-call.log")"
podman-compose -p "$compose_project" -f "$compose_file" down -v >"$work/compose-down.log" 2>&1 \
  || fail "[6/7] podman-compose down: $(tail -n 3 "$work/compose-down.log")"
[[ -z "$(podman ps -a -q --filter "label=io.podman.compose.project=$compose_project")" ]] \
  || fail "[6/7] podman-compose down left containers behind"
log "[6/7] compose: PASS — up -d atomd healthy in $compose_cold s, one call OK, down -v removed it ($((SECONDS - t)) s)"
