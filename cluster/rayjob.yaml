# KubeRay RayJob for catch pre-training (https://docs.ray.io/en/latest/cluster/kubernetes/getting-started/rayjob-quick-start.html).
#   kubectl apply -f cluster/rayjob.yaml
#   kubectl get rayjob physlearn-pretrain-catch ; kubectl logs -l job-name=physlearn-pretrain-catch
# The image must contain this repository installed (`pip install .`); build one from a Dockerfile
# based on rayproject/ray:2.60.0-py311-cpu that copies the repo and runs `pip install .`.
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: physlearn-pretrain-catch
spec:
  entrypoint: physlearn agent pretrain-catch --config configs/catch.yaml --set rollout.workers=8 --set run_dir=/tmp/runs/catch
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    working_dir: /app
    env_vars:
      PYTHONUNBUFFERED: "1"
  rayClusterSpec:
    rayVersion: "2.60.0"
    headGroupSpec:
      rayStartParams:
        dashboard-host: "0.0.0.0"
        num-cpus: "2"
      template:
        spec:
          containers:
            - name: ray-head
              image: physlearn:latest
              resources:
                limits: {cpu: "2", memory: "8Gi"}
                requests: {cpu: "2", memory: "8Gi"}
              ports:
                - {containerPort: 6379, name: gcs-server}
                - {containerPort: 8265, name: dashboard}
                - {containerPort: 10001, name: client}
    workerGroupSpecs:
      - groupName: rollout
        replicas: 2
        minReplicas: 1
        maxReplicas: 4
        rayStartParams:
          num-cpus: "4"
        template:
          spec:
            containers:
              - name: ray-worker
                image: physlearn:latest
                resources:
                  limits: {cpu: "4", memory: "8Gi"}
                  requests: {cpu: "4", memory: "8Gi"}
