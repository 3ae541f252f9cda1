# A pod that mounts the runs volume (PersistentVolumeClaim physlearn-runs) so its files can be copied out once the
# RayJob's cluster is gone (the claim is ReadWriteOnce: apply this after the job has finished):
#   kubectl apply -f cluster/fetch-results.yaml && kubectl wait --for=condition=Ready pod/physlearn-fetch
#   kubectl exec physlearn-fetch -- ls /mnt/physlearn/runs/compare          # report.md, summary.json, units/ ...
#   kubectl cp physlearn-fetch:/mnt/physlearn/runs/compare runs/cluster/compare
#   kubectl delete pod physlearn-fetch                                        # the volume and its files stay
apiVersion: v1
kind: Pod
metadata:
  name: physlearn-fetch
spec:
  restartPolicy: Never
  containers:
    - name: fetch
      image: busybox:1.36            # kubectl cp needs tar in the container; busybox has it
      command: ["sleep", "3600"]
      volumeMounts:
        - {name: physlearn-runs, mountPath: /mnt/physlearn}
  volumes:
    - name: physlearn-runs
      persistentVolumeClaim: {claimName: physlearn-runs}
