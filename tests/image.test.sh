#!/bin/sh
# image.test.sh — the Docker image built from docker/Dockerfile with podman and run for real
# (scripts/image-test.sh, `make image-test`): a key, an enrolment, a search, a clean stop.
# Once per `make test`, in the plain pass: the image holds its own release build, so the
# sanitizer pass has nothing of its own to add.
cd "$(dirname "$0")/.." || exit 1
if [ "${SAN:-0}" = 1 ]; then
    echo "skip: image.san: not in the sanitizer build (the image builds its own release binary)"
    echo "image: 0 passed, 0 failed, 1 skipped"
    exit 0
fi
exec scripts/image-test.sh
