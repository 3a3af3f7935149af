# In-cluster address of atomd: atomd.atom-gym.svc.cluster.local:50051 (plain gRPC over HTTP/2).
apiVersion: v1
kind: Service
metadata:
  name: atomd
  namespace: atom-gym
  labels:
    app.kubernetes.io/name: atomd
    app.kubernetes.io/part-of: atom-gym
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: atomd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
