# Included by err_include_parent.yaml: 'thread' is not a process key (threads is).
processes:
  - name: b
    thread: 2
    components:
      - {class: cornfusion_test::ToySink, name: b}
