# Error: a component without 'class'.
processes:
  - name: p
    components:
      - name: sink
