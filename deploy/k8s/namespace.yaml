# Everything of AToM Gym lives in one namespace: kubectl apply -f deploy/k8s/
apiVersion: v1
kind: Namespace
metadata:
  name: atom-gym
