# A sweep as a Kubernetes Indexed Job: each of the `completions` pods renders one contiguous
# chunk of the frames into a shared volume (raymarch reads its chunk from JOB_COMPLETION_INDEX,
# which Kubernetes sets, and RAYMARCH_CHUNK_COUNT, which must equal `completions`). The second
# Job stitches the folder once every frame is there.
#
#   kubectl apply -f examples/cluster/job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/raymarch-sweep
#   kubectl logs job/raymarch-stitch
#
# The image needs raymarch and an EGL driver (the NVIDIA container toolkit's, for GPUs; Mesa's
# llvmpipe on CPUs). A pod that fails is retried (backoffLimitPerIndex, Kubernetes 1.29+); it
# skips the frames its chunk already finished. Every pod must run the same command.
apiVersion: batch/v1
kind: Job
metadata:
  name: raymarch-sweep
spec:
  completionMode: Indexed
  completions: 40            # the number of chunks: RAYMARCH_CHUNK_COUNT below must be the same
  parallelism: 8             # pods at a time
  backoffLimitPerIndex: 3
  maxFailedIndexes: 5
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: registry.example.org/raymarch:latest     # an image with raymarch installed
          command: ["raymarch", "animate", "--frames", "4000", "--size", "1920x1080", "--ssaa", "2",
                    "-o", "/frames/sweep", "-q"]
          env:
            - name: RAYMARCH_CHUNK_COUNT
              value: "40"
          resources:
            limits:
              nvidia.com/gpu: 1                           # the pod sees this GPU only (--egl-device N if EGL lists another first)
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: raymarch-frames                    # ReadWriteMany: every pod writes into it
---
# Stitching: `raymarch animate --stitch` writes nothing while frames are missing, so this pod
# tries again every minute until the sweep's frames are all there (or its deadline passes).
apiVersion: batch/v1
kind: Job
metadata:
  name: raymarch-stitch
spec:
  backoffLimit: 2
  activeDeadlineSeconds: 172800
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: stitch
          image: registry.example.org/raymarch:latest
          command: ["sh", "-c", "until raymarch animate --stitch /frames/sweep -o /frames/sweep.mp4; do sleep 60; done"]
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: raymarch-frames
