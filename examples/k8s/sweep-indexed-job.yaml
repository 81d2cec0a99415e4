# Kubernetes: a sweep as an Indexed Job, one shard per completion index, then a Job that
# merges the shards. Both mount the same volume at /results (a ReadWriteMany claim).
#   kubectl apply -f sweep-indexed-job.yaml -l step=shards
#   kubectl wait --for=condition=complete job/tracksim-sweep --timeout=1h
#   kubectl apply -f sweep-indexed-job.yaml -l step=merge
# The image needs tracksim on its PATH (e.g. built with `cargo install --path .`).
apiVersion: batch/v1
kind: Job
metadata:
  name: tracksim-sweep
  labels:
    step: shards
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: tracksim:latest
          env:
            - name: GRID
              value: "circle --vref 0.1:0.8:0.1 --to 0.1,0.05 --plant kinematic,physics"
            - name: OUT
              value: /results/sweep-circle
          command: ["sh", "-c"]
          args:
            - tracksim sweep $GRID --shards 4 --out "$OUT/shard-$JOB_COMPLETION_INDEX"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: tracksim-results
---
apiVersion: batch/v1
kind: Job
metadata:
  name: tracksim-merge
  labels:
    step: merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: tracksim:latest
          env:
            - name: OUT
              value: /results/sweep-circle
          command: ["sh", "-c"]
          args:
            - tracksim sweep merge "$OUT"/shard-* --out "$OUT/merged"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: tracksim-results
