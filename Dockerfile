# clothstrata: the HTTP API with its certified n <= 6 store built into the image.
# Built and run by scripts/docker-smoke (see README, "Docker"). Works with the legacy builder
# (DOCKER_BUILDKIT=0) and with BuildKit; uses only `python3`, so the base can be python:*-slim
# or a plain Debian with python3, python3-venv and ca-certificates (docker-smoke makes one with
# debootstrap where no registry is reachable).
ARG BASE_IMAGE=python:3.11-slim

# ---- stage 1: dependencies, the package, the store ---------------------------------------
FROM ${BASE_IMAGE} AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONDONTWRITEBYTECODE=1 \
    PATH=/opt/venv/bin:$PATH
WORKDIR /src
# The dependencies first, from pyproject.toml pinned by constraints.txt: a code edit reuses this
# layer. build-ca.pem (optional; docker-smoke adds the machine's CA bundle to the context) is
# what pip trusts, for a build behind a TLS-intercepting proxy.
COPY pyproject.toml constraints.txt build-ca.pe[m] ./
RUN if [ -f build-ca.pem ]; then export PIP_CERT=/src/build-ca.pem; fi \
 && python3 -m venv /opt/venv \
 && python3 -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > requirements.txt \
 && pip install --quiet -c constraints.txt -r requirements.txt setuptools wheel
COPY README.md alembic.ini ./
COPY migrations ./migrations
COPY service ./service
# a plain (non-editable) install: no egg-info, nothing of /src needed at run time; then
# the store, built (every witness re-verified) from ./migrations and sealed read-only
RUN pip install --quiet --no-deps --no-build-isolation . \
 && clothstrata build --n-max 6 --adjacency exact --database-url /app/data/clothstrata.sqlite --quiet \
 && clothstrata tables --database-url /app/data/clothstrata.sqlite \
 && chmod 0444 /app/data/clothstrata.sqlite && chmod 0555 /app/data \
 && pip uninstall --quiet --yes setuptools wheel pip \
 && find /opt/venv/lib -depth -type d \( -name __pycache__ -o -name tests \) -exec rm -rf {} + \
 && python3 -m compileall -q -j 0 --invalidation-mode unchecked-hash /opt/venv/lib

# ---- stage 2: runtime --------------------------------------------------------------------
FROM ${BASE_IMAGE} AS runtime
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    CLOTHSTRATA_DATABASE_URL=/app/data/clothstrata.sqlite \
    MPLCONFIGDIR=/dev/shm/clothstrata-matplotlib
# matplotlib (the picture routes) insists on a writable cache directory, else it makes one in
# /tmp: /dev/shm is the one memory file system a container has even with --read-only
# a regular (non-system) account: uid 10001 lies in useradd's UID_MIN..UID_MAX, no warning
RUN groupadd --gid 10001 clothstrata \
 && useradd --uid 10001 --gid clothstrata --no-create-home --no-log-init --home-dir /nonexistent \
        --shell /usr/sbin/nologin clothstrata
COPY --from=build /opt/venv /opt/venv
COPY --from=build /app/data /app/data
WORKDIR /app
USER 10001:10001
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=4s --start-period=30s --retries=3 \
    CMD ["python3", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=3).status == 200 else 1)"]
CMD ["clothstrata", "serve", "--host", "0.0.0.0", "--port", "8000"]
