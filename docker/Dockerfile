# docker/Dockerfile — the swkdd daemon image: Debian bookworm, two stages.
#
#   docker build -f docker/Dockerfile -t swkdd .        (from the repository root)
#   docker run -v swkdd-data:/var/lib/swkdd -p 8080:8080 swkdd
#
# The build stage runs scripts/build-release.sh, the script tests/release_build.test.sh
# runs on every `make test`, so these steps are proven without a Docker engine. The
# runtime stage gets only the libraries (docker/runtime-packages.txt, checked against
# the binary by that script), a non-root user and the database on a volume.
# docs/operations.md describes running it; docker/compose.yaml adds TLS and API keys.

# ---- build ------------------------------------------------------------------------
FROM debian:bookworm AS build
WORKDIR /src
# Dependencies first, in their own layer: a source change does not reinstall them.
COPY scripts/deps.sh scripts/deps.sh
RUN scripts/deps.sh --build && rm -rf /var/lib/apt/lists/*
COPY . .
RUN JOBS="$(nproc)" scripts/build-release.sh /out

# ---- runtime ----------------------------------------------------------------------
FROM debian:bookworm-slim
COPY --from=build /out/usr/local/share/swkdd/runtime-packages.txt /usr/local/share/swkdd/
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        $(sed 's/#.*//' /usr/local/share/swkdd/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/*
# A fixed uid/gid so that volumes and secret files can be given to it on the host.
RUN groupadd --gid 10001 swkdd \
 && useradd --uid 10001 --gid swkdd --no-create-home --home-dir /var/lib/swkdd \
        --shell /usr/sbin/nologin swkdd \
 && install -d -o swkdd -g swkdd -m 0750 /var/lib/swkdd
COPY --from=build /out/ /

USER swkdd
WORKDIR /var/lib/swkdd
VOLUME ["/var/lib/swkdd"]
EXPOSE 8080
# /healthz needs no key. With TLS, set SWKDD_HEALTH_URL=https://127.0.0.1:PORT/healthz
# (-k: the check is about liveness, not the certificate; compose.yaml does this).
ENV SWKDD_HEALTH_URL=http://127.0.0.1:8080/healthz
HEALTHCHECK --interval=30s --timeout=5s --start-period=120s --retries=3 \
    CMD curl -fsS -k --max-time 4 -o /dev/null "$SWKDD_HEALTH_URL" || exit 1
# SIGTERM: the daemon drains requests and bulk-job entries (up to 60 s), checkpoints,
# exits 0. Give `docker stop` more than that: docker stop -t 75 / stop_grace_period.
STOPSIGNAL SIGTERM
ENTRYPOINT ["swkdd"]
CMD ["serve", "--listen", "0.0.0.0:8080", "--db", "/var/lib/swkdd/swkdd.db"]
