# atomd as a Deployment. Environments and predictor sessions live in the memory of one pod,
# and a gRPC channel stays on the pod it connected to (Services balance per connection), so a
# client keeps its envs as long as it keeps its channel. Scale clients across replicas by
# giving each client its own channel; a client that reconnects elsewhere gets NOT_FOUND for
# old ids and creates new ones. Probes use Kubernetes' native gRPC probes (>= 1.24) against
# grpc.health.v1.Health, which atomd serves without a token. Every other call needs the bearer
# token of Secret atomd-token (key `token`), which must exist first:
#   kubectl -n atom-gym create secret generic atomd-token --from-literal=token="$(openssl rand -hex 32)"
apiVersion: apps/v1
kind: Deployment
metadata:
  name: atomd
  namespace: atom-gym
  labels:
    app.kubernetes.io/name: atomd
    app.kubernetes.io/part-of: atom-gym
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: atomd
  template:
    metadata:
      labels:
        app.kubernetes.io/name: atomd
        app.kubernetes.io/part-of: atom-gym
    spec:
      # SIGTERM → atomd stops accepting and lets in-flight calls finish (--shutdown-grace 30).
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001  # the token file is group-readable for this group
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: atomd
          image: atom-gym:latest  # push to your registry and put its name here
          imagePullPolicy: IfNotPresent
          # Appended to the image's ENTRYPOINT (atomd --listen 0.0.0.0:50051).
          args:
            - --workers=2
            - --max-envs=256
            - --max-sessions=256
            - --idle-timeout=600
            - --max-session-memory-mb=1536
            - --shutdown-grace=30
            - --auth-token-file=/run/secrets/atomd/token
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          readinessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 1
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi  # > --max-session-memory-mb plus the envs and gRPC buffers
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: token
              mountPath: /run/secrets/atomd
              readOnly: true
      volumes:
        - name: token
          secret:
            secretName: atomd-token
            defaultMode: 0440
            optional: false  # also: podman 4.3's kube play crashes when `optional` is absent
