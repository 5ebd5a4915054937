# Error: common/sinks.yaml says dds.domain_id 7, this file 1.
dds:
  domain_id: 1
include:
  - file: common/sinks.yaml
