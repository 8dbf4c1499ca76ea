# syntax=docker/dockerfile:1
#
# graspd: the gRPC + REST grasp-planning server.
#
#   docker build -t graspd .
#   docker run --rm -p 50051:50051 -p 8080:8080 graspd
#
# Build stage: the release binary, with BuildKit cache mounts for the cargo registry and the
# target directory (the binary is copied out of the cached target before the step ends).
FROM rust:1.95-bookworm AS builder
WORKDIR /src
COPY Cargo.toml Cargo.lock build.rs ./
COPY src ./src
COPY crates ./crates
COPY proto ./proto
COPY benches ./benches
COPY ui ./ui
RUN --mount=type=cache,target=/usr/local/cargo/registry,sharing=locked \
    --mount=type=cache,target=/usr/local/cargo/git,sharing=locked \
    --mount=type=cache,target=/src/target,sharing=locked \
    cargo build --release --locked --bin graspd \
    && install -D -m 0755 target/release/graspd /out/usr/local/bin/graspd \
    && strip --strip-debug /out/usr/local/bin/graspd
# The store volume, owned by the runtime user: distroless has no shell to mkdir/chown in.
RUN mkdir -p /out/data && chown 65532:65532 /out/data

# Runtime stage: glibc + libgcc + CA certificates, no shell, no package manager.
FROM gcr.io/distroless/cc-debian12:nonroot
COPY --from=builder /out/usr/local/bin/graspd /usr/local/bin/graspd
COPY --from=builder --chown=65532:65532 /out/data /data
COPY meshes /usr/share/graspd/meshes
# Every flag of `graspd serve` has a GRASPD_* variable (`graspd serve --help`); override
# them with `docker run -e` or a Kubernetes ConfigMap. Inside the container the listeners
# bind all interfaces.
ENV GRASPD_GRPC_ADDR=0.0.0.0:50051 \
    GRASPD_HTTP_ADDR=0.0.0.0:8080 \
    GRASPD_STORE=/data \
    GRASPD_PRELOAD=/usr/share/graspd/meshes \
    GRASPD_LOG_FORMAT=json
USER 65532:65532
EXPOSE 50051 8080
VOLUME ["/data"]
# Liveness over HTTP (GET /healthz on GRASPD_HTTP_ADDR, 0.0.0.0 probed on loopback); exec
# form, since there is no shell. `graspd healthcheck --ready --grpc` checks readiness and the
# gRPC health service too.
HEALTHCHECK --interval=10s --timeout=5s --start-period=15s --retries=3 \
    CMD ["/usr/local/bin/graspd", "healthcheck"]
ENTRYPOINT ["/usr/local/bin/graspd"]
CMD ["serve"]
