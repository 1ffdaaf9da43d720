# The dashboard in a container: `docker build -t rehab-dashboard .` then
# `docker run --rm -p 8080:8080 rehab-dashboard` and open http://localhost:8080/.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    NUMBA_CACHE_DIR=/home/rehab/.cache/numba

RUN useradd --create-home --uid 10001 rehab

WORKDIR /src
COPY pyproject.toml README.md ./
COPY rehab_dashboard ./rehab_dashboard
# rehab_dashboard/assets is a link to the top-level assets/ (scenarios and rules): copy both
COPY assets ./assets
RUN pip install .

USER rehab
WORKDIR /home/rehab
# compile the simulation kernel once, into the image (numba's on-disk cache)
RUN rehab-dashboard simulate --scenario paper-variable-force --set session.iterations=1
EXPOSE 8080
# --host 0.0.0.0 so the published port reaches the server inside the container.
CMD ["rehab-dashboard", "serve", "--host", "0.0.0.0", "--port", "8080"]
