# syntax=docker/dockerfile:1
# skyplan service image. Build from the repository root:
#   docker build -f docker/Dockerfile -t skyplan .
# or use docker/compose.yaml.

# ---- build stage -----------------------------------------------------------
FROM rust:1-slim-bookworm AS build
WORKDIR /src

# 1. Dependency layer: manifests plus empty targets, so `cargo build` compiles
#    only the dependencies. This layer is reused until Cargo.toml/Cargo.lock change.
COPY Cargo.toml Cargo.lock ./
COPY crates/core/Cargo.toml crates/core/Cargo.toml
COPY crates/client/Cargo.toml crates/client/Cargo.toml
COPY docker/stub-workspace.sh /usr/local/bin/stub-workspace
RUN sh /usr/local/bin/stub-workspace \
 && cargo build --release --locked --bin skyplan \
 && rm -rf src crates/core/src crates/core/benches crates/client/src crates/client/build.rs

# 2. The source itself.
COPY . .
RUN touch src/main.rs src/lib.rs crates/core/src/lib.rs \
 && cargo build --release --locked --bin skyplan \
 && cp target/release/skyplan /usr/local/bin/skyplan

# ---- runtime stage ---------------------------------------------------------
FROM debian:bookworm-slim AS runtime
RUN groupadd --system --gid 10001 skyplan \
 && useradd --system --uid 10001 --gid skyplan --home-dir /var/lib/skyplan --create-home skyplan \
 && mkdir -p /var/lib/skyplan/data \
 && chown -R skyplan:skyplan /var/lib/skyplan
COPY --from=build /usr/local/bin/skyplan /usr/local/bin/skyplan

# Configuration by environment (see the README's configuration table).
ENV SKYPLAN_ADDR=0.0.0.0:8080 \
    SKYPLAN_DATABASE_URL=sqlite:///var/lib/skyplan/data/skyplan.db \
    SKYPLAN_LOG_FORMAT=json
WORKDIR /var/lib/skyplan
VOLUME ["/var/lib/skyplan/data"]
USER 10001:10001
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/skyplan", "healthcheck", "--url", "http://127.0.0.1:8080/healthz"]
ENTRYPOINT ["/usr/local/bin/skyplan"]
CMD ["serve"]
