# Render a shot as a Kubernetes Indexed Job: the pod with completion index
# K of N renders the frames f of the shot with f mod N == K, so the N pods
# render every frame once between them (docs/scenes.md, "Rendering a shot
# on many machines").
#
#   kubectl apply -f examples/jobs/render-shot.yaml
#
# N is `completions`; the `/8` of --shard below must be the same number.
# The image needs shadec on its PATH and the repository's examples/ under
# /work; the frames go to a volume every pod can write (ReadWriteMany). A
# pod that fails is started again for the same index: with --skip-existing
# it renders only the frames still missing, and no frame is ever left
# half-written under its own name.
apiVersion: batch/v1
kind: Job
metadata:
  name: render-shot
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: shadec:latest
          workingDir: /work
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec shadec render examples/scenes/corona.toml
              --frames 0..239 --fps 24 --spp 16
              --shard "$JOB_COMPLETION_INDEX/8" --skip-existing
              -o /frames/corona_%04d.png
          resources:
            requests:
              cpu: "8"
              memory: 2Gi
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: render-frames
