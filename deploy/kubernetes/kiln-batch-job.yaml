# kiln batch as a Kubernetes Indexed Job: pod k runs lines k*COUNT .. k*COUNT+COUNT-1 of the
# jobs file (kiln batch reads the index from $JOB_COMPLETION_INDEX, which Kubernetes sets in
# every pod of an Indexed Job). See deploy/README.md. Not tested here (no cluster): written
# against the batch/v1 Job API (Indexed completion mode, Kubernetes 1.24+).
apiVersion: batch/v1
kind: Job
metadata:
  name: kiln-batch
spec:
  completionMode: Indexed
  # completions = ceil(command lines / COUNT); parallelism = pods at once (like --max-running).
  completions: 4
  parallelism: 2
  # A pod that fails (a line exited non-zero) is retried up to backoffLimitPerIndex times
  # (Kubernetes 1.29+; on older clusters replace it by backoffLimit, which counts the failures
  # of all pods together); each retry skips the lines whose stamp holds, so it redoes only what
  # failed.
  backoffLimitPerIndex: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: kiln
          # An image with kiln installed (cmake --install build --prefix /opt/kiln on Debian 12).
          image: registry.example/kiln:0.1
          command: ["/opt/kiln/bin/kiln", "batch", "/assets/assets.jobs", "--count", "8", "--threads", "2"]
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - name: assets
              mountPath: /assets
      volumes:
        # Shared storage that every pod reads its inputs from and writes its outputs, status
        # files (assets.jobs.status/) and stamps to: a ReadWriteMany volume.
        - name: assets
          persistentVolumeClaim:
            claimName: kiln-assets
