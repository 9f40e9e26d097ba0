# flexcreep image: Debian's FEniCSx + flexcreep in /opt/flexcreep/.venv.
#   docker build -t flexcreep .                      (Debian 12; --build-arg DEBIAN=trixie for 13)
#   docker run --rm -v "$PWD/out:/out" flexcreep     (default scene -> /out/paper_arm)
#   docker run --rm -v "$PWD/out:/out" flexcreep run demos/X.toml --out /out/x
ARG DEBIAN=bookworm
FROM debian:${DEBIAN}-slim

WORKDIR /opt/flexcreep
COPY . .
RUN bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*

# MPI as root inside the container; no CMA single-copy (ptrace is restricted in containers;
# parameter name of the OpenMPI 4.1 in Debian 12).
ENV OMPI_ALLOW_RUN_AS_ROOT=1 \
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    OMPI_MCA_btl_vader_single_copy_mechanism=none

ENTRYPOINT ["/opt/flexcreep/.venv/bin/flexcreep"]
CMD ["run", "--out", "/out/paper_arm"]
