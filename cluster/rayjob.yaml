# KubeRay RayJob for catch pre-training (https://docs.ray.io/en/latest/cluster/kubernetes/getting-started/rayjob-quick-start.html).
#   docker build -f cluster/Dockerfile -t physlearn:0.1.0 .     # then push it where the cluster pulls images from
#   kubectl apply -f cluster/rayjob.yaml
#   kubectl get rayjob physlearn-pretrain-catch ; kubectl logs -l job-name=physlearn-pretrain-catch
# The image holds physlearn installed (configs and reference data inside), so the job needs no working_dir and
# names its config by name. The head runs the job's driver (the learner) and offers no CPUs to tasks, so rollout
# actors land on the rollout workers. Outputs go to STORAGE, a persistent volume mounted on the head at
# /mnt/physlearn, which outlives the RayJob's cluster (deleted after the job by shutdownAfterJobFinishes).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: physlearn-runs
spec:
  accessModes: [ReadWriteOnce]      # only the head (the driver) writes: tasks return results to it
  resources:
    requests:
      storage: 20Gi
---
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: physlearn-pretrain-catch
spec:
  entrypoint: python -m physlearn agent pretrain-catch --config catch --set rollout.workers=8 --set run_dir=/mnt/physlearn/runs/catch
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    env_vars:
      PYTHONUNBUFFERED: "1"
      RAY_JOB_STOP_WAIT_TIME_S: "60"   # `ray job stop` waits this long for the last checkpoint (default 3 s)
  rayClusterSpec:
    rayVersion: "2.61.0"             # = RAY_VERSION in cluster/Dockerfile
    headGroupSpec:
      rayStartParams:
        dashboard-host: "0.0.0.0"
        num-cpus: "0"                # the learner's node: no rollout actors beside it
      template:
        spec:
          containers:
            - name: ray-head
              image: physlearn:0.1.0
              resources:
                limits: {cpu: "2", memory: "8Gi"}
                requests: {cpu: "2", memory: "8Gi"}
              ports:
                - {containerPort: 6379, name: gcs-server}
                - {containerPort: 8265, name: dashboard}
                - {containerPort: 10001, name: client}
              volumeMounts:
                - {name: physlearn-runs, mountPath: /mnt/physlearn}
          volumes:
            - name: physlearn-runs
              persistentVolumeClaim: {claimName: physlearn-runs}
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
                image: physlearn:0.1.0
                resources:
                  limits: {cpu: "4", memory: "8Gi"}
                  requests: {cpu: "4", memory: "8Gi"}
