axes:
  - name: X
    node: 1
  - name: X
    node: 1
