# Error: common/needs_arg.yaml requires 'robot', and args does not give it.
include:
  - file: common/needs_arg.yaml
