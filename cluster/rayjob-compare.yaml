# KubeRay RayJob: the comparison (`physlearn experiment compare`, configs/compare.yaml: 10 held-out worlds x 3 seeds
# x 7 methods) with its 210 units spread over the worker pods as Ray tasks of 1 CPU, 48 at a time (parallel_units).
# Every step (operator, image, results) is in cluster/README.md, "Kubernetes (KubeRay)". In short:
#   docker build -f cluster/Dockerfile -t REGISTRY/physlearn:0.1.0 . && docker push REGISTRY/physlearn:0.1.0
#   sed 's|image: physlearn:0.1.0|image: REGISTRY/physlearn:0.1.0|' cluster/rayjob-compare.yaml | kubectl apply -f -
#   kubectl get rayjob physlearn-compare -w        # JOB STATUS SUCCEEDED when the report is written
#   kubectl apply -f cluster/fetch-results.yaml && kubectl wait --for=condition=Ready pod/physlearn-fetch
#   kubectl cp physlearn-fetch:/mnt/physlearn/runs/compare runs/cluster/compare
# The driver runs on the head, which offers no CPUs to tasks: it pre-trains the predictor, learns the catch agent
# (its rollout actors on the workers), then files every unit's curve, checkpoints and TensorBoard events that the
# tasks send back, into run_dir on the volume. Units run in temporary directories of the worker pods and need no
# volume. Re-applying the same RayJob after a failure resumes: finished stages and units on the volume are kept.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: physlearn-runs
spec:
  accessModes: [ReadWriteOnce]      # only the head (the driver) writes: units return their results to it
  resources:
    requests:
      storage: 20Gi
---
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: physlearn-compare
spec:
  entrypoint: >-
    python -m physlearn experiment compare --config compare --no-progress
    --set parallel_units=48 --set run_dir=/mnt/physlearn/runs/compare
  shutdownAfterJobFinishes: true    # the Ray cluster goes when the job ends; the volume stays
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    env_vars:
      PYTHONUNBUFFERED: "1"
      RAY_JOB_STOP_WAIT_TIME_S: "60"   # `ray job stop` waits this long for the stages in flight to save (default 3 s)
  rayClusterSpec:
    rayVersion: "2.61.0"             # = RAY_VERSION in cluster/Dockerfile
    headGroupSpec:
      rayStartParams:
        dashboard-host: "0.0.0.0"
        num-cpus: "0"                # the driver's node: no units or rollout actors beside it
      template:
        spec:
          containers:
            - name: ray-head
              image: physlearn:0.1.0
              resources:
                limits: {cpu: "4", memory: "16Gi"}
                requests: {cpu: "4", memory: "16Gi"}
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
      - groupName: units
        replicas: 3                  # 3 x 16 CPUs = parallel_units: every unit of a wave has its own core
        minReplicas: 1
        maxReplicas: 4
        rayStartParams:
          num-cpus: "16"
        template:
          spec:
            containers:
              - name: ray-worker
                image: physlearn:0.1.0
                resources:
                  limits: {cpu: "16", memory: "32Gi"}
                  requests: {cpu: "16", memory: "32Gi"}
