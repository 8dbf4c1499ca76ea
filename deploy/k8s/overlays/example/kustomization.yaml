# An example environment: its own namespace, a pinned image, three replicas, a larger HPA
# range, and an S3-compatible store inside the cluster (plain HTTP).
#   kubectl apply -k deploy/k8s/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: graspd-example
resources:
  - namespace.yaml
  - ../../base
  # Example credentials (the base ships none).
  - secret.yaml
images:
  - name: ghcr.io/example/graspd
    newName: registry.example.com/robotics/graspd
    newTag: 0.1.0
replicas:
  - name: graspd
    count: 3
patches:
  - path: hpa-patch.yaml
  - path: s3-endpoint-patch.yaml
