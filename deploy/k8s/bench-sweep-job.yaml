# The benchmark sweep as an Indexed Job: completion index i runs scenario SCENARIOS[i mod S]
# with seed FIRST_SEED + i div S (S = number of scenarios), every predictor, all rounds —
# completions = S × SEEDS pods, `parallelism` at a time, each an independent closed-loop run
# (atom-bench in-process: nothing shared, so it scales with the cluster). EXTRA_ARGS is
# appended to atom-bench's arguments: e.g. "--server atomd.atom-gym.svc:50051
# --auth-token-file /run/secrets/atomd/token" (with the token Secret mounted there) runs the
# same sweep through the service, "--predictors cv,sf --rounds 2" a smaller one.
# Results: /results/<scenario>-seed<seed>/ on the atom-bench-results claim.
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
  completions: 12  # 3 scenarios × 4 seeds: keep equal to |SCENARIOS| × SEEDS below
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
            - name: SCENARIOS
              value: "exchange,corridor,doorway"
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
              n=$(echo "$SCENARIOS" | tr ',' '\n' | wc -l)
              i=$JOB_COMPLETION_INDEX
              scenario=$(echo "$SCENARIOS" | tr ',' '\n' | sed -n "$((i % n + 1))p")
              seed=$((FIRST_SEED + i / n))
              echo "index $i: scenario $scenario seed $seed"
              # EXTRA_ARGS is split into words on purpose (no quotes inside it).
              exec atom-bench --scenario "$scenario" --seed "$seed" --seeds 1 --jobs 2 --no-plots \
                --out "/results/${scenario}-seed${seed}" $EXTRA_ARGS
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
