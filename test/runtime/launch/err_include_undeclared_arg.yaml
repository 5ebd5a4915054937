# Error: args sets 'depht', which common/sinks.yaml does not declare.
include:
  - file: common/sinks.yaml
    args: {depht: 3}
