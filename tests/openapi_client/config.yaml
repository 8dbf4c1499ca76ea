# openapi-python-client's configuration for graspd's client (scripts/openapi-client generates
# one from a running server's /openapi.json with it: `--config tests/openapi_client/config.yaml`).
# The GLB answers (`model/gltf-binary`: GET /v1/meshes/{id}/geometry, and a plan with
# `Accept: model/gltf-binary`) are raw bytes, which the generator knows as
# application/octet-stream: the generated call returns them as a `File`.
content_type_overrides:
  model/gltf-binary: application/octet-stream
# No formatter runs on the generated code (it would need ruff).
post_hooks: []
