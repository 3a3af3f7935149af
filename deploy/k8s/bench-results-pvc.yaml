# Where the sweep's pods write their results, one directory per (scenario, seed). Pods run on
# different nodes, so the claim must be ReadWriteMany (NFS, CephFS, a cloud file store…).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: atom-bench-results
  namespace: atom-gym
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 5Gi
