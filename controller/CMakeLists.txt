# load-controller (issue: co-simulation service). Empty until then.
