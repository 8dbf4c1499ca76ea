# graspd on Kubernetes: `kubectl apply -k deploy/k8s/overlays/example` (or your own overlay
# on top of this base). See deploy/README.md. The base has no Secret: the Deployment needs
# `graspd-secrets` with GRASPD_API_KEY, which the overlay (or an operator) provides.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: graspd
    includeSelectors: false
resources:
  - configmap.yaml
  - deployment.yaml
  - services.yaml
  - hpa.yaml
  - pdb.yaml
