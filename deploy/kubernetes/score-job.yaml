# One Kubernetes Indexed Job scores a fleet's recordings: pod I runs shard I of N
# (`--shards N`, I from JOB_COMPLETION_INDEX, which Kubernetes sets in an Indexed Job).
# The recordings, the manifest and the results sit on one shared volume (/data here: a
# ReadWriteMany PersistentVolumeClaim). After it completes, run reduce-job.yaml.
# deploy/README.md says how; tests/it/fleet.rs runs this file's command for every index.
apiVersion: batch/v1
kind: Job
metadata:
  name: robot-vitals-score
  labels:
    app.kubernetes.io/name: robot-vitals
spec:
  completionMode: Indexed
  # N: keep it equal to --shards below.
  completions: 8
  parallelism: 8
  # A pod that fails (evicted, OOM-killed, node lost) is retried on its own index; the rerun
  # skips the recordings its predecessor finished.
  backoffLimitPerIndex: 3
  maxFailedIndexes: 2
  # A replacement starts only once the failed pod is gone: one writer per shard.
  podReplacementPolicy: Failed
  template:
    metadata:
      labels:
        app.kubernetes.io/name: robot-vitals
    spec:
      restartPolicy: Never
      containers:
        - name: score
          # An image with the binary: `cargo install --path . --no-default-features` (no viewer).
          image: registry.example.com/robot-vitals:0.1.0
          command:
            - robot-vitals
            - batch
            - --manifest
            - /data/manifest.txt
            - --shards
            - "8"
            - --profile
            - husky
            - --out
            - /data/results
          env:
            # One analysis thread per requested core.
            - name: RAYON_NUM_THREADS
              value: "2"
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: fleet-recordings
