# The co-simulation as three containers over TCP, with a results volume.
#   bash scripts/containers.sh run      (makes the images, then podman-compose up; see docs/containers.md)
# The controller's exit code is the run's (0 complete, 4 solver lost). The same topology without
# containers: docker/launch.sh.
services:
  solver:
    build: { context: .., dockerfile: docker/solver.Dockerfile }
    volumes: [results:/results]
  analyzer:
    build: { context: .., dockerfile: docker/analyzer.Dockerfile }
    depends_on: [solver]
  controller:
    build: { context: .., dockerfile: docker/controller.Dockerfile }
    depends_on: [solver, analyzer]
    volumes: [results:/results]
    command: ["${DEMLAB_SCENARIO:-scenarios/quick.toml}", "--out", "/results/run"]
volumes:
  results: {}
