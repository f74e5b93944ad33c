# Protobuf messages of the co-simulation (issue: co-simulation service). Empty until then.
