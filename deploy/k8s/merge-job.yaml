# The follow-up of sweep-job.yaml: joins the shards in /results/shards into /results/merged
# (results.csv, results.parquet, results.jsonl, sweep_summary.json, figures). `emsopt sweep merge` exits
# non-zero when points are missing or duplicated, so the Job fails (after listing them)
# rather than publish a partial sweep as whole. Apply it once the sweep Job is complete:
#   kubectl wait --for=condition=complete job/emsopt-sweep --timeout=24h
#   kubectl apply -f deploy/k8s/merge-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: emsopt-sweep-merge
  labels:
    app.kubernetes.io/name: emsopt
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: emsopt
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 65534
        fsGroup: 65534
      containers:
        - name: merge
          image: emsopt:0.1.0
          # The shell expands the glob; emsopt is the image's entrypoint otherwise.
          command: ["/bin/sh", "-c"]
          args: ["exec emsopt -q sweep merge /config/sweep.toml /results/shards/* --out /results/merged"]
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              memory: 1Gi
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
