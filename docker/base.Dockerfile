# demlab-base: the Debian 12 base image that scripts/containers.sh makes with debootstrap from Debian's
# packages (the runtime libraries only: ZeroMQ, Protobuf, HDF5, OpenMP, toml++, cpp-httplib), with
# demlab's programs as scripts/build.sh built them on a Debian 12 host, and the scenarios. The three
# service images start from it.
#   bash scripts/containers.sh build
FROM localhost/demlab-debian12:bookworm
COPY build/solver/dem-solver build/controller/load-controller build/analyzer/analyzer build/cli/demlab /usr/local/bin/
COPY scenarios/ /demlab/scenarios/
WORKDIR /demlab
ENTRYPOINT ["demlab"]
CMD ["run", "scenarios/quick.toml", "--out", "/results/quick"]
