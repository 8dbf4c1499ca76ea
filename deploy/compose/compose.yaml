# graspd on one host: two replicas over one S3 store, Envoy in front (requests balanced per
# call, mesh-scoped calls routed by the x-mesh-id header), Prometheus scraping both.
#
#   docker compose -f deploy/compose/compose.yaml up --build
#   grpc: localhost:50051   REST: http://localhost:8080   Prometheus: http://localhost:9090
#   Envoy admin: http://localhost:9901
name: graspd

x-graspd: &graspd
  build:
    context: ../..
    dockerfile: Dockerfile
  image: graspd:local
  environment:
    GRASPD_GRPC_ADDR: "0.0.0.0:50051"
    GRASPD_HTTP_ADDR: "0.0.0.0:8080"
    GRASPD_STORE: "s3://graspd/meshes"
    GRASPD_PRELOAD: "/usr/share/graspd/meshes"
    GRASPD_COMPUTE_THREADS: "2"
    GRASPD_SHUTDOWN_GRACE: "10s"
    GRASPD_LOG_FORMAT: "json"
    AWS_ENDPOINT: "http://s3:8014"
    AWS_ALLOW_HTTP: "true"
    AWS_REGION: "us-east-1"
    AWS_ACCESS_KEY_ID: "graspd"
    AWS_SECRET_ACCESS_KEY: "graspd-trial-secret"
  # Uploads are staged in the image's /tmp; the store is S3, so the /data volume is unused.
  read_only: true
  tmpfs:
    - /tmp
  stop_grace_period: 20s
  healthcheck:
    test: ["CMD", "/usr/local/bin/graspd", "healthcheck", "--ready", "--grpc"]
    interval: 5s
    timeout: 4s
    retries: 3
    start_period: 20s
  depends_on:
    s3:
      condition: service_healthy
    s3-init:
      condition: service_completed_successfully
  restart: unless-stopped

services:
  s3:
    build: ./s3
    image: graspd-s3s-fs:0.14.1
    command:
      - --host
      - 0.0.0.0
      - --port
      - "8014"
      - --access-key
      - graspd
      - --secret-key
      - graspd-trial-secret
      - /data
    volumes:
      - s3-data:/data
    # The graspd replicas reach it on the compose network; published on loopback only (for
    # inspecting the bucket from this machine), since its credentials are trial values.
    ports:
      - "127.0.0.1:8014:8014"
    healthcheck:
      # No curl in the image: a TCP connect with bash.
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8014"]
      interval: 3s
      timeout: 2s
      retries: 10

  # s3s-fs maps a bucket to a directory under its root: creating /data/graspd creates the
  # bucket `graspd`. Runs once, on the same volume, as the same user.
  s3-init:
    build: ./s3
    image: graspd-s3s-fs:0.14.1
    entrypoint: ["mkdir", "-p", "/data/graspd"]
    command: []
    volumes:
      - s3-data:/data
    restart: "no"

  graspd-1:
    <<: *graspd
    hostname: graspd-1

  graspd-2:
    <<: *graspd
    hostname: graspd-2

  envoy:
    image: envoyproxy/envoy:v1.34-latest
    command: ["envoy", "-c", "/etc/envoy/envoy.yaml", "--log-level", "info"]
    volumes:
      - ./envoy.yaml:/etc/envoy/envoy.yaml:ro
    ports:
      - "50051:50051"
      - "8080:8080"
      # The admin interface has no authentication (it can stop Envoy): loopback only.
      - "127.0.0.1:9901:9901"
    depends_on:
      - graspd-1
      - graspd-2

  prometheus:
    image: prom/prometheus:v3.4.0
    command: ["--config.file=/etc/prometheus/prometheus.yml"]
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "9090:9090"
    depends_on:
      - graspd-1
      - graspd-2

volumes:
  s3-data:
