# dem-solver: control on ROUTER tcp 5555, data on PUB tcp 5556.
FROM demlab-base
EXPOSE 5555 5556
ENTRYPOINT ["dem-solver", "--bind-control", "tcp://0.0.0.0:5555", "--bind-data", "tcp://0.0.0.0:5556", "--lost-checkpoint", "/results/lost.ckpt"]
