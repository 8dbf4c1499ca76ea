# Settings of `graspd serve`: every flag has a GRASPD_* variable (`graspd serve --help`).
# The object-store credentials are in the Secret `graspd-secrets` (the overlay provides it).
apiVersion: v1
kind: ConfigMap
metadata:
  name: graspd-config
  labels:
    app.kubernetes.io/name: graspd
data:
  # Listen on every interface of the pod; the container ports in deployment.yaml match.
  GRASPD_GRPC_ADDR: "0.0.0.0:50051"
  GRASPD_HTTP_ADDR: "0.0.0.0:8080"
  # One object store shared by every replica (meshes are content-addressed, so replicas and
  # restarts agree on ids). Uploads are staged in /tmp (an emptyDir: the root filesystem
  # is read-only).
  GRASPD_STORE: "s3://graspd/meshes"
  GRASPD_STAGING_DIR: "/tmp"
  GRASPD_STORE_TIMEOUT: "10s"
  GRASPD_STORE_RETRIES: "2"
  AWS_REGION: "us-east-1"
  # The sample meshes of the image (idempotent uploads; drop for production).
  GRASPD_PRELOAD: "/usr/share/graspd/meshes"
  # Compute threads = the CPU limit (0 would mean one per core of the node).
  GRASPD_COMPUTE_THREADS: "2"
  GRASPD_IO_THREADS: "2"
  GRASPD_CACHE_BYTES: "512M"
  GRASPD_MAX_QUEUE: "64"
  GRASPD_DEFAULT_TIMEOUT: "60s"
  # terminationGracePeriodSeconds (30) > preStop sleep (5) + this grace (15).
  GRASPD_SHUTDOWN_GRACE: "15s"
  GRASPD_LOG_FORMAT: "json"
  GRASPD_LOG: "info"
