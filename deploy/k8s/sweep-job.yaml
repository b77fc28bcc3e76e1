# An emsopt sweep as a Kubernetes Indexed Job: pod K (JOB_COMPLETION_INDEX, 0-based) runs
# shard K+1 of 16 (`--shard auto/16`) into /results/shards/K on a shared volume; a pod that
# is retried resumes its shard (the points already in results.jsonl are skipped). Then
# merge-job.yaml joins the shards. The image is the repository's Dockerfile:
#
#   docker build -t emsopt:0.1.0 .                     # push it where the cluster pulls from
#   kubectl create configmap emsopt-sweep --from-file=sweep.toml=sweeps/battery_alternator.toml
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete job/emsopt-sweep --timeout=24h
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# N (completions, parallelism and the /16 of --shard) is set in one place each below: keep
# the three equal. Per pod: one core and memory for one point at a time: the request is what
# `emsopt sweep sweep.toml --plan` gives as task_memory_mb (the measured peak of the sweep's
# largest strategy on its longest cycle, half again for headroom: 160 MB for BL1 + OPTI1 +
# RT1 + DP1 on the Artemis Rural Road, DP1 over the polarisation peaking at 91 MB; the README,
# Sweeps, has every strategy's figure), the limit twice that; set both from --plan.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: emsopt-sweep-results
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: emsopt-sweep
  labels:
    app.kubernetes.io/name: emsopt
    app.kubernetes.io/component: sweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 32
  template:
    metadata:
      labels:
        app.kubernetes.io/name: emsopt
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: OnFailure
      securityContext:
        runAsNonRoot: true
        runAsUser: 65534
        fsGroup: 65534
      containers:
        - name: shard
          image: emsopt:0.1.0
          args: ["-q", "sweep", "/config/sweep.toml", "--shard", "auto/16",
                 "--out", "/results/shards/$(JOB_COMPLETION_INDEX)"]
          env:
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: RAYON_NUM_THREADS
              value: "1"
          resources:
            requests:
              cpu: "1"
              memory: 160Mi
            limits:
              memory: 320Mi
          volumeMounts:
            - name: config
              mountPath: /config
              readOnly: true
            - name: results
              mountPath: /results
      volumes:
        - name: config
          configMap:
            name: emsopt-sweep
        - name: results
          persistentVolumeClaim:
            claimName: emsopt-sweep-results
