# Error: unknown top-level key 'proceses'.
proceses:
  - name: p
