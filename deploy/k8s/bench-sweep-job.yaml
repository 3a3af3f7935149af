# The benchmark sweep as an Indexed Job: completion index i runs atom-bench on SCENARIO (default
# "all": every built-in scenario, read from the image's atom-bench, so the Job names none) with
# seed FIRST_SEED + i, every predictor, all rounds — completions = SEEDS pods, `parallelism` at a
# time, each an independent closed-loop run (atom-bench in-process: nothing shared, so it scales
# with the cluster). EXTRA_ARGS is appended to atom-bench's arguments: e.g.
# "--server atomd.atom-gym.svc:50051 --auth-token-file /run/secrets/atomd/token" (with the token
# Secret mounted there) runs the same sweep through the service, "--predictors cv,sf --rounds 2"
# a smaller one. Results: /results/seed<seed>/ on the atom-bench-results claim;
# deploy/kube_variant.py merge joins the shards' metrics.csv in atom-bench's own row order.
apiVersion: batch/v1
kind: Job
metadata:
  name: atom-bench-sweep
  namespace: atom-gym
  labels:
    app.kubernetes.io/name: atom-bench-sweep
    app.kubernetes.io/part-of: atom-gym
spec:
  completionMode: Indexed
  completions: 4  # one pod per seed: keep equal to SEEDS below
  parallelism: 4
  backoffLimit: 6
  template:
    metadata:
      labels:
        app.kubernetes.io/name: atom-bench-sweep
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: bench
          image: atom-gym:latest
          imagePullPolicy: IfNotPresent
          env:
            - name: SCENARIO
              value: "all"
            - name: SEEDS
              value: "4"
            - name: FIRST_SEED
              value: "0"
            - name: EXTRA_ARGS
              value: ""
          # JOB_COMPLETION_INDEX is set by Kubernetes for Indexed Jobs.
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              seed=$((FIRST_SEED + JOB_COMPLETION_INDEX))
              echo "index $JOB_COMPLETION_INDEX: scenario $SCENARIO seed $seed"
              # EXTRA_ARGS is split into words on purpose (no quotes inside it).
              exec atom-bench --scenario "$SCENARIO" --seed "$seed" --seeds 1 --jobs 2 --no-plots \
                --out "/results/seed${seed}" $EXTRA_ARGS
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: results
              mountPath: /results
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: atom-bench-results
        - name: tmp
          emptyDir: {}
