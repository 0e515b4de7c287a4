# syntax=docker/dockerfile:1
# clothstrata: the HTTP API with its certified n <= 6 store built into the image.
# Not built on the machine it was written on (no Docker engine there): see README, "Docker".

# ---- stage 1: install, build the store -------------------------------------------------
FROM python:3.11-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONDONTWRITEBYTECODE=1
RUN python -m venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH
WORKDIR /app
COPY pyproject.toml README.md alembic.ini ./
COPY service ./service
COPY migrations ./migrations
# editable: the store's migrations are found beside the package, and /app is copied as is below
RUN pip install -e .
# the store is built (and every witness re-verified) at image build time, then sealed read-only
RUN clothstrata build --n-max 6 --adjacency exact --database-url /app/data/clothstrata.sqlite --quiet \
 && clothstrata tables --database-url /app/data/clothstrata.sqlite \
 && chmod 0444 /app/data/clothstrata.sqlite && chmod 0555 /app/data

# ---- stage 2: runtime ------------------------------------------------------------------
FROM python:3.11-slim AS runtime
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    CLOTHSTRATA_DATABASE_URL=/app/data/clothstrata.sqlite
RUN groupadd --system --gid 10001 clothstrata \
 && useradd --system --uid 10001 --gid clothstrata --no-create-home --shell /usr/sbin/nologin clothstrata
COPY --from=build /opt/venv /opt/venv
COPY --from=build /app /app
WORKDIR /app
USER clothstrata:clothstrata
EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=4).status == 200 else 1)"]
CMD ["clothstrata", "serve", "--host", "0.0.0.0", "--port", "8000"]
