# docker/compose.yaml — swkdd on a lab network: HTTPS, API keys, the database on a volume.
#
#   docker compose -f docker/compose.yaml up -d --build
#
# Before the first start, put the secrets next to this file (docs/operations.md shows
# how to make them): secrets/tls.crt and secrets/tls.key (PEM), and one file per API key,
# secrets/key.ROLE.NAME (ROLE reader, writer or admin), each holding one key on its first
# line. The files must be readable by uid 10001 (the image's swkdd user), e.g.
#   chgrp 10001 secrets/* && chmod 0440 secrets/*
# Compose mounts file secrets as they are on the host (it ignores mode/uid/gid).
#
# The `keys` service stores a salted hash of each key file in the database
# (docker/keys-from-secrets.sh) and exits; the daemon starts when it has succeeded.
# The daemon listens on all interfaces inside the container, which it only does with
# keys (no --allow-anonymous here). The flags --tls-cert, --tls-key and
# `swkdd keys create --key-file` are listed in docs/operations.md, "Flags this
# deployment relies on".
name: swkdd

x-image: &image
  image: swkdd:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile

services:
  keys:
    <<: *image
    entrypoint: ["swkdd-keys-from-secrets", "/var/lib/swkdd/swkdd.db", "/run/secrets"]
    volumes:
      - swkdd-data:/var/lib/swkdd
    secrets:
      - key.admin.lab-admin
      - key.writer.intake
      - key.reader.search
    restart: "no"

  swkdd:
    <<: *image
    depends_on:
      keys:
        condition: service_completed_successfully
    command:
      - serve
      - --listen=0.0.0.0:8443
      - --db=/var/lib/swkdd/swkdd.db
      - --tls-cert=/run/secrets/tls.crt
      - --tls-key=/run/secrets/tls.key
      - --max-upload-mb=256
      - --workers=2
    ports:
      - "8443:8443"
    volumes:
      - swkdd-data:/var/lib/swkdd
    secrets:
      - tls.crt
      - tls.key
    environment:
      SWKDD_HEALTH_URL: https://127.0.0.1:8443/healthz
    # SIGTERM drains requests and bulk-job entries for up to 60 s, then checkpoints.
    stop_grace_period: 75s
    restart: unless-stopped
    read_only: true          # the daemon writes only to its volume
    tmpfs:
      - /tmp
    cap_drop:
      - ALL
    security_opt:
      - no-new-privileges:true
    logging:                 # one JSON object per line on stderr
      driver: json-file
      options:
        max-size: "50m"
        max-file: "5"

volumes:
  swkdd-data:

secrets:
  tls.crt:
    file: ./secrets/tls.crt
  tls.key:
    file: ./secrets/tls.key
  key.admin.lab-admin:
    file: ./secrets/key.admin.lab-admin
  key.writer.intake:
    file: ./secrets/key.writer.intake
  key.reader.search:
    file: ./secrets/key.reader.search
