# emsopt in a container: the CLI and the FMU library, as ./install.sh lays them out, for the
# Kubernetes sweep in deploy/k8s. Built from this repository:
#   docker build -t emsopt:0.1.0 .
FROM rust:1.89-bookworm AS build
WORKDIR /src
COPY . .
RUN PREFIX=/opt/emsopt ./install.sh && strip /opt/emsopt/bin/emsopt

FROM debian:bookworm-slim
COPY --from=build /opt/emsopt /opt/emsopt
COPY sweeps /opt/emsopt/share/sweeps
COPY scenarios /opt/emsopt/share/scenarios
ENV PATH=/opt/emsopt/bin:$PATH
# A sweep's points are independent: one core per pod (see deploy/k8s/sweep-job.yaml).
ENV RAYON_NUM_THREADS=1
USER 65534:65534
WORKDIR /results
ENTRYPOINT ["emsopt"]
CMD ["--help"]
