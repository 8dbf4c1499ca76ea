# EXAMPLE values, for this example overlay only: a real overlay creates the Secret out of band
# (sealed-secrets, external-secrets) or writes its own. The base ships none: its pods do not
# start until the Secret `graspd-secrets` exists with a GRASPD_API_KEY (a blank key is refused
# by graspd at start-up).
apiVersion: v1
kind: Secret
metadata:
  name: graspd-secrets
  labels:
    app.kubernetes.io/name: graspd
type: Opaque
stringData:
  # Bearer keys accepted by both transports (comma-separated); /healthz, /readyz, /metrics
  # and the gRPC health service stay open for probes and scrapes.
  GRASPD_API_KEY: "change-me-1,change-me-2"
  AWS_ACCESS_KEY_ID: "change-me"
  AWS_SECRET_ACCESS_KEY: "change-me"
